// The latency paths: one configuration or one pose per call, arguments read through numpy's C API
// (a pointer in nanoseconds). Each returns None for any argument it does not take as it is (not a
// float64 C-contiguous aligned native array of the right size, or holding NaN), so that the
// caller's checked path answers, or words the error.
#pragma once
#include <nanobind/nanobind.h>

namespace fk {
void bind_latency(nanobind::module_& m);
}
