#pragma once
// The halo exchange that completes a distributed SumFields (docs/parallel.md,
// "Sum fields"): the contributions a process made to its halo are added into
// the neighbours' blocks (x first, then y, so corners travel in two hops), and
// the completed blocks' edges are copied back into the neighbours' halos (y,
// then x). Only the four neighbours of the Cartesian split are talked to; the
// integers make the result independent of the order of the additions.
#include <functional>
#include <memory>

#include "cellfield/solver/comm.hpp"
#include "cellfield/solver/decomposition.hpp"
#include "cellfield/solver/sum_fields.hpp"

namespace cellfield::solver {

std::function<void(SumFields&)> make_halo_exchange(std::shared_ptr<const Comm> comm, const Decomposition& d);

}  // namespace cellfield::solver
