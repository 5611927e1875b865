// Optimised kernels for SUNDIALS' serial N_Vector and dense SUNMatrix, installed into a
// vector's (or matrix's) own operation table. IDA spends most of its own time in these
// few loops over the state; a distribution's libsundials may be built without
// optimisation (Debian's 6.4.1 is), so the engine compiles them itself. Clones made by
// N_VClone copy the table, so installing them on the vectors given to IDAInit covers
// every vector IDA allocates. Semantics are those of the serial module, element by
// element (z may alias an input).
#pragma once

#include "usrt/sundials_version.hpp"

namespace usrt {

// Replaces the arithmetic, norm and fused operations of a serial vector (and enables the
// fused ones).
void install_serial_kernels(N_Vector v);

// Replaces the zeroing of a dense matrix.
void install_dense_zero(SUNMatrix A);

}  // namespace usrt
