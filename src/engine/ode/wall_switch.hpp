#pragma once
// Internal: a process-wide switch of the ODE backend for the benchmark and the test that compare a reference-model
// world's wall collided in every step (as before 2026-12-21) with the wall collided only within reach of a module
// (ode_engine.cpp, OdeEngine::collide). The two give the same contacts in the same order; only the cost differs.
// No ODE type here, so that tests need not include <ode/ode.h>.

namespace modloco::detail {

/// true: every reference-model world of this process collides the wall's boxes in every step. Default false.
void set_walls_always_collided(bool on);

}  // namespace modloco::detail
