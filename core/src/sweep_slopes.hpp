#pragma once
// The kernels' f'(v) on 8-lane vectors, shared by the sweep's sums (sweep_field.cpp) and its tail bound
// (sweep_tail.cpp). Private to the core. Everything here is always inlined into the ISA clones
// (target_clones) of its callers, so each clone has its own copy built for its ISA.
#include "sphx/kernel.hpp"
#include "sphx/sweep.hpp"

namespace sphx::detail {

// One vector of kSweepBlock doubles: GCC lowers it to one AVX-512, two AVX2 or four SSE2 registers.
using Block = double __attribute__((vector_size(kSweepBlock * sizeof(double))));

// f'(v) of each kernel (kernel.hpp) on the lanes of a Block, inside the support (the callers mask the
// rest), the piece chosen by v against its boundaries. M4's inner piece is chosen by d² < h² instead
// (`inner`, the test its grid boundaries h_k make exactly); f' is continuous at every boundary, so either
// test gives the same value to rounding.
// They and the lambdas over them pass Blocks by value, always inlined into the ISA clones of their callers
// (pressureBlock, cellSum, tailBlock), so no call has the ABI that -Wpsabi warns of.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
struct SlopeM4 {  // eq. (2)
  [[gnu::always_inline]] static Block fp(Block v, auto inner) {
    const Block t = 2.0 - v;
    return inner ? v * (-3.0 + 2.25 * v) : -0.75 * t * t;
  }
};
struct SlopeM5 {  // (5/2 − v)⁴ − 5(3/2 − v)⁴ + 10(1/2 − v)⁴
  [[gnu::always_inline]] static Block fp(Block v, auto) {
    const Block a = 2.5 - v, b = 1.5 - v;
    const Block outer = -4.0 * (a * a * a);
    return v < 0.5 ? v * (-30.0 + 24.0 * v * v) : v < 1.5 ? outer + 20.0 * (b * b * b) : outer;
  }
};
struct SlopeM6 {  // (3 − v)⁵ − 6(2 − v)⁵ + 15(1 − v)⁵
  [[gnu::always_inline]] static Block fp(Block v, auto) {
    const Block a = 3.0 - v, b = 2.0 - v, a2 = a * a, b2 = b * b;
    const Block outer = -5.0 * (a2 * a2);
    return v < 1.0 ? v * (-120.0 + v * v * (120.0 - 50.0 * v)) : v < 2.0 ? outer + 30.0 * (b2 * b2) : outer;
  }
};
struct SlopeC2 {  // t⁴(1 + 2v), t = 1 − v/2: f' = −5 v t³
  [[gnu::always_inline]] static Block fp(Block v, auto) {
    const Block t = 1.0 - 0.5 * v;
    return -5.0 * v * (t * t * t);
  }
};
struct SlopeC4 {  // t⁶(1 + 3v + 35v²/12): f' = −(7/3) v t⁵ (2 + 5v)
  [[gnu::always_inline]] static Block fp(Block v, auto) {
    const Block t = 1.0 - 0.5 * v, t2 = t * t;
    return (-7.0 / 3.0) * v * (t2 * t2 * t) * (2.0 + 5.0 * v);
  }
};
struct SlopeC6 {  // t⁸(1 + 4v + 25v²/4 + 4v³): f' = −(11/4) v t⁷ (2 + 7v + 8v²)
  [[gnu::always_inline]] static Block fp(Block v, auto) {
    const Block t = 1.0 - 0.5 * v, t2 = t * t, t4 = t2 * t2;
    return -2.75 * v * (t4 * t2 * t) * (2.0 + v * (7.0 + 8.0 * v));
  }
};

// f(Slope{}) for the slope of a run-time kernel: inlined into each ISA clone of its caller.
template <class F>
[[gnu::always_inline]] inline void withSlope(KernelKind k, F&& f) {
  switch (k) {
    case KernelKind::M5: f(SlopeM5{}); return;
    case KernelKind::M6: f(SlopeM6{}); return;
    case KernelKind::WendlandC2: f(SlopeC2{}); return;
    case KernelKind::WendlandC4: f(SlopeC4{}); return;
    case KernelKind::WendlandC6: f(SlopeC6{}); return;
    case KernelKind::M4: break;
  }
  f(SlopeM4{});
}
#pragma GCC diagnostic pop

}  // namespace sphx::detail
