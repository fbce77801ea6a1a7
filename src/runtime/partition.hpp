// P nodes split into L groups of P/L: the paper's virtual rendering nodes.
#pragma once

#include <cassert>

namespace tvvr::runtime {

// Group g holds nodes g*size .. g*size+size-1; a node's rank in its group is its brick id.
class partition {
public:
    // P >= 1 and L dividing P (pipeline::make_plan checks what the user asked for).
    partition(int processors, int groups) : p_(processors), l_(groups) {
        assert(processors >= 1 && groups >= 1 && processors % groups == 0);
    }

    int processors() const { return p_; }
    int groups() const { return l_; }
    int group_size() const { return p_ / l_; }
    int group_of(int node) const { return node / group_size(); }
    int rank_of(int node) const { return node % group_size(); }
    int node_of(int group, int rank) const { return group * group_size() + rank; }
    // The group that renders frame f (the f-th of the run, whatever series step it shows):
    // frames go round-robin over the groups.
    int group_for_frame(int frame) const { return frame % l_; }

private:
    int p_, l_;
};

}  // namespace tvvr::runtime
