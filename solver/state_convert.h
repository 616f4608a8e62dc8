#pragma once
// State<From> -> State<To>: every real converted with static_cast (round to nearest), integers,
// flags, pairs, names, time (double) and step copied. float -> double is exact, so
// float -> double -> float is the identity: a float run is written to a results file in double
// and restored from it bit for bit (solver/io/run.cpp); double -> float rounds each value once.
#include "solver/state.h"

namespace pbpm {

template <class To, class From>
State<To> convertState(const State<From>& s);

}  // namespace pbpm
