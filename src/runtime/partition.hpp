// P nodes split into L groups of P/L: the paper's virtual rendering nodes.
#pragma once

namespace tvvr::runtime {

// Group g holds nodes g*size .. g*size+size-1; a node's rank in its group is its brick id.
class partition {
public:
    // Throws tvvr::error when P < 1, or L does not divide P (L < 1 and L > P included); the
    // message lists the valid values of L.
    partition(int processors, int groups);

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
