#include "usrt/ida_handles.hpp"

#include <stdexcept>
#include <string>

#include "usrt/eigen_linear_solver.hpp"

namespace usrt {

void ida_fail(const char* call, int flag) {
  throw std::runtime_error(std::string(call) + " failed: " + IDAGetReturnFlagName(flag));
}

IdaHandles::IdaHandles(int size) : n(size) {
  ida_check("SUNContext_Create", SUNContext_Create(nullptr, &ctx));
  y = N_VNew_Serial(n, ctx);
  yp = N_VNew_Serial(n, ctx);
  id = N_VNew_Serial(n, ctx);
  A = SUNDenseMatrix(n, n, ctx);
  if (!y || !yp || !id || !A) {
    this->~IdaHandles();
    throw std::runtime_error("SUNDIALS: out of memory");
  }
  N_VEnableFusedOps_Serial(y, SUNTRUE);  // IDA's vector arithmetic in fewer passes
  N_VEnableFusedOps_Serial(yp, SUNTRUE);
  LS = eigen_dense_linear_solver(n, ctx);
  mem = IDACreate(ctx);
  if (!LS || !mem) {
    this->~IdaHandles();
    throw std::runtime_error("SUNDIALS: out of memory");
  }
}

IdaHandles::~IdaHandles() {
  if (mem) IDAFree(&mem);
  if (LS) SUNLinSolFree(LS);
  if (A) SUNMatDestroy(A);
  if (id) N_VDestroy(id);
  if (yp) N_VDestroy(yp);
  if (y) N_VDestroy(y);
  if (ctx) SUNContext_Free(&ctx);
  mem = nullptr, LS = nullptr, A = nullptr, id = yp = y = nullptr, ctx = nullptr;
}

}  // namespace usrt
