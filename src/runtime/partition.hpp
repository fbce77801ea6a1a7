// P nodes split into L groups of P/L: the paper's virtual rendering nodes.
#pragma once

#include <string>
#include <vector>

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
    // The group that renders time step s: steps go round-robin over the groups.
    int group_for_step(int step) const { return step % l_; }

    // The divisors of P, ascending: every valid L.
    static std::vector<int> valid_groups(int processors);

private:
    int p_, l_;
};

}  // namespace tvvr::runtime
