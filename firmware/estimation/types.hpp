// The estimator's value types are the basic layer's, shared with hal/ and drivers/.
#pragma once

#include "base/types.hpp"
