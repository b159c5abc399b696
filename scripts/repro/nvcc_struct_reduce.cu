// Stand-alone repro of the nvcc 13 miscompile behind the CUDA reduction bug (docs/validation.md,
// "Long run"): build with  nvcc -O3 -arch=sm_90 nvcc_struct_reduce.cu  and run on the device.
// Expected mass 2399995; the H100 run of 2026-12-13 printed 1048574. Not part of the build.
#include <cstdio>
#include <cstdint>
#include <cuda_runtime.h>
constexpr int K = 4;
struct S { double mass, ke, px, py, pz, comp, nf, vmax2, wmax2, emax; double pv[K]; double a, b, c, d, e; };
struct OldOp {
  __device__ S operator()(const S& a, const S& b) const {
    S r{a.mass + b.mass, a.ke + b.ke, a.px + b.px, a.py + b.py, a.pz + b.pz, a.comp + b.comp,
        a.nf + b.nf, fmax(a.vmax2, b.vmax2), fmax(a.wmax2, b.wmax2), fmax(a.emax, b.emax), {},
        a.a + b.a, a.b + b.b, a.c + b.c, a.d + b.d, a.e + b.e};
    for (int k = 0; k < K; ++k) r.pv[k] = a.pv[k] + b.pv[k];
    return r;
  }
};
struct Gen {
  const double* m;
  __device__ S operator()(std::int64_t i) const {
    S s{0, 0, 0, 0, 0, 0, 0, 0, 0, -1e300, {}, 0, 0, 0, 0, 0};
    s.mass = m[i]; s.nf = 1.0; s.ke = 0.5 * m[i];
    return s;
  }
};
template <typename T, typename G, typename Op>
__global__ void red_old(std::int64_t n, G gen, Op op, T id, T* out) {
  __shared__ T sh[256];
  T acc = id;
  for (std::int64_t i = blockIdx.x * 256ll + threadIdx.x; i < n; i += 256ll * gridDim.x) acc = op(acc, gen(i));
  sh[threadIdx.x] = acc;
  __syncthreads();
  for (unsigned w = 128; w > 0; w /= 2) { if (threadIdx.x < w) sh[threadIdx.x] = op(sh[threadIdx.x], sh[threadIdx.x + w]); __syncthreads(); }
  if (threadIdx.x == 0) out[blockIdx.x] = sh[0];
}
int main() {
  const std::int64_t n = 600000;
  double* h = new double[n]; double ref = 0;
  for (std::int64_t i = 0; i < n; ++i) { h[i] = 1.0 + (i % 7); ref += h[i]; }
  double* d; cudaMalloc(&d, n * 8); cudaMemcpy(d, h, n * 8, cudaMemcpyHostToDevice);
  S* part; cudaMalloc(&part, 1025 * sizeof(S));
  S id{0, 0, 0, 0, 0, 0, 0, 0, 0, -1e300, {}, 0, 0, 0, 0, 0};
  red_old<<<1024, 256>>>(n, Gen{d}, OldOp{}, id, part);
  S* hp = new S[1024]; cudaMemcpy(hp, part, 1024 * sizeof(S), cudaMemcpyDeviceToHost);
  double m = 0, nf = 0; for (int b = 0; b < 1024; ++b) { m += hp[b].mass; nf += hp[b].nf; }
  printf("old op stage1 (host-summed partials): mass %.1f nf %.0f ; expected %.1f %lld ; err %s\n", m, nf, ref, (long long)n, cudaGetErrorString(cudaGetLastError()));
  return 0;
}
