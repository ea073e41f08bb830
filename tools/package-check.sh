#!/usr/bin/env bash
# Installs a HIPS package on THIS machine, checks it, and purges it again (CI's package stage;
# run it as root on a throwaway Debian 12 machine or container):
#   tools/package-check.sh hips_<version>_amd64.deb
# 1. dpkg -i; 2. systemd-analyze verify and security --offline=yes of the installed unit
# (exposure <= HIPS_EXPOSURE_MAX, default 4.0); 3. /usr/bin/hips --version equals the package
# version; 4. `hips run --simulate` of the bundled recording as the service user with the
# installed configuration, which must leave a recording with that version in its metadata;
# 5. dpkg --purge, after which no file, folder or user of the package is left.
# systemd need not be the running init (CI containers): nothing here talks to a running systemd.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
deb="${1:?usage: $0 hips_VERSION_ARCH.deb}"
max="${HIPS_EXPOSURE_MAX:-4.0}"
unit=/lib/systemd/system/hips.service
fail() { echo "package-check: FAIL: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "run as root (it installs and purges the package)"

version="$(dpkg-deb -f "$deb" Version)"
echo "== dpkg -i $(basename "$deb") (version $version)"
dpkg -i "$deb"
getent passwd hips > /dev/null || fail "no service user hips after install"
id -nG hips | grep -qw dialout || fail "hips is not in dialout (serial ports)"
[ "$(stat -c %U:%a /var/lib/hips)" = hips:750 ] || fail "/var/lib/hips is $(stat -c %U:%a /var/lib/hips)"
dpkg-query --showformat='${Conffiles}\n' --show hips | grep -q ' /etc/hips/hips.toml ' ||
  fail "/etc/hips/hips.toml is not a conffile"

echo "== systemd-analyze verify / security of $unit"
systemd-analyze verify "$unit"
# --threshold counts in tenths of the printed exposure level (4.0 -> 40).
threshold="$(awk -v m="$max" 'BEGIN { printf "%d", m * 10 + 0.5 }')"
systemd-analyze security --offline=yes --threshold="$threshold" "$unit" | tail -1 ||
  fail "exposure above $max"

echo "== /usr/bin/hips --version"
got="$(/usr/bin/hips --version)"
echo "$got"
[ "$got" = "hips $version" ] || fail "--version says '$got', the package is $version"

echo "== hips run --simulate as the service user, installed configuration"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cp "$here/data/bundled/recording.csv" "$scratch/"
chmod 755 "$scratch"
chmod 644 "$scratch/recording.csv"
runuser -u hips -- /usr/bin/hips run --config /etc/hips/hips.toml \
  --simulate "$scratch/recording.csv" --sim-speed 0 2> "$scratch/run.log" ||
  { cat "$scratch/run.log" >&2; fail "hips run --simulate failed"; }
grep -v "^hips run: health:" "$scratch/run.log" || true
rec="$(ls /var/lib/hips/*-0001.csv)" || fail "no recording in /var/lib/hips"
[ "$(stat -c %U "$rec")" = hips ] || fail "$rec is not owned by hips"
grep -qx "# version: $version" "$rec" || fail "$rec has no '# version: $version' line"
echo "recording $rec: $(wc -l < "$rec") lines"

echo "== dpkg --purge hips"
dpkg --purge hips
if dpkg-query -W hips > /dev/null 2>&1; then
  dpkg-query -W -f='${Status}\n' hips | grep -q "not-installed" || fail "hips still known to dpkg"
fi
for f in /usr/bin/hips "$unit" /lib/udev/rules.d/60-hips.rules /usr/lib/sysusers.d/hips.conf \
         /usr/lib/tmpfiles.d/hips.conf /usr/lib/modules-load.d/hips.conf /etc/hips /var/lib/hips /usr/share/doc/hips; do
  [ ! -e "$f" ] || fail "$f left after the purge"
done
! getent passwd hips > /dev/null || fail "user hips left after the purge"
echo "package-check: OK ($version)"
