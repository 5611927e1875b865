// The SUNDIALS headers the engine uses, for the releases CMakeLists.txt accepts (6.x and 7.x),
// and the few names that differ between them. IDAS (IDA with sensitivities, the same forward
// API and return codes) stands in for IDA where only IDAS is installed (USRT_WITH_IDAS).
#pragma once

#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sunmatrix/sunmatrix_dense.h>

#ifdef USRT_WITH_IDAS
#include <idas/idas.h>
#else
#include <ida/ida.h>
#endif

#if SUNDIALS_VERSION_MAJOR < 6 || SUNDIALS_VERSION_MAJOR > 7
#error "usrt supports SUNDIALS 6.x and 7.x"
#endif

namespace usrt::sun {

#if SUNDIALS_VERSION_MAJOR >= 7
inline const SUNComm no_communicator = SUN_COMM_NULL;  // SUNContext_Create's communicator: none (serial)
constexpr int success = SUN_SUCCESS;                    // a linear solver's success (SUNLS_SUCCESS until 7)
#else
inline void* const no_communicator = nullptr;
constexpr int success = SUNLS_SUCCESS;
#endif

}  // namespace usrt::sun
