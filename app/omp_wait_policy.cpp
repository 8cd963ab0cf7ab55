// The default OpenMP wait policy of the fvpm executable: passive, unless the user has set one.
//
// libgomp's default lets idle threads spin for a while at every barrier. A run has several
// barriers per stage, so two runs sharing the cores (a study with --jobs 2, two users) spin
// against each other: two concurrent two-thread runs of Taylor-Green 60^2 took 2.4x as long as
// the same runs with one thread each. With passive waiting the idle threads sleep at once
// (docs/results.md, "Sharing the cores", has the measurements, also of a lone run).
//
// libgomp reads OMP_WAIT_POLICY when it is loaded, before main(), so the variable is set from
// the executable's .preinit_array, which the dynamic loader runs before the initialisers of the
// shared libraries. setenv(..., 0) keeps a policy the user gave. The Python module cannot do
// this (the interpreter has loaded libgomp by then): set OMP_WAIT_POLICY=passive there yourself.
#include <cstdlib>

namespace {

void passive_wait_unless_set(int, char**, char**) { setenv("OMP_WAIT_POLICY", "passive", 0); }

__attribute__((section(".preinit_array"), used)) void (*const kPreinit)(int, char**, char**) = passive_wait_unless_set;

}  // namespace
