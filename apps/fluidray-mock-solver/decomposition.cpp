// decomposition.cpp — slab decomposition, migration and ghost exchange of the mock solver (MPI).
#include "decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

namespace fluidray::mock {
namespace {

int comm_rank(MPI_Comm comm) {
    int r = 0;
    MPI_Comm_rank(comm, &r);
    return r;
}
int comm_size(MPI_Comm comm) {
    int s = 1;
    MPI_Comm_size(comm, &s);
    return s;
}

// Particles are plain data; they travel as bytes.
void alltoallv_particles(const std::vector<Particle>& send, const std::vector<int>& send_counts,
                         std::vector<Particle>& recv, std::vector<int>& recv_counts,
                         std::vector<int>& recv_displs, MPI_Comm comm) {
    const int size = comm_size(comm);
    recv_counts.assign(size, 0);
    MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm);
    std::vector<int> sb(size), sd(size), rb(size), rd(size);
    recv_displs.assign(size, 0);
    int s_off = 0, r_off = 0;
    const int bytes = static_cast<int>(sizeof(Particle));
    for (int r = 0; r < size; ++r) {
        sb[r] = send_counts[r] * bytes;
        sd[r] = s_off * bytes;
        rb[r] = recv_counts[r] * bytes;
        rd[r] = r_off * bytes;
        recv_displs[r] = r_off;
        s_off += send_counts[r];
        r_off += recv_counts[r];
    }
    recv.resize(static_cast<std::size_t>(r_off));
    MPI_Alltoallv(send.data(), sb.data(), sd.data(), MPI_BYTE, recv.data(), rb.data(), rd.data(),
                  MPI_BYTE, comm);
}

// The particles the plan sends, each shifted by its periods along z.
std::vector<Particle> pack_ghosts(const std::vector<Particle>& parts, const GhostPlan& plan) {
    std::vector<Particle> send(plan.send_index.size());
    for (std::size_t s = 0; s < send.size(); ++s) {
        send[s] = parts[static_cast<std::size_t>(plan.send_index[s])];
        if (plan.send_shift[s] != 0) send[s].x[2] += plan.send_shift[s] * plan.period;
    }
    return send;
}

} // namespace

int Slabs::owner(double x) const {
    // cuts[0] = -inf, so upper_bound never returns begin().
    const auto it = std::upper_bound(cuts.begin(), cuts.end(), x);
    const int r = static_cast<int>(it - cuts.begin()) - 1;
    return std::clamp(r, 0, static_cast<int>(cuts.size()) - 2);
}

std::vector<int64_t> x_histogram(const std::vector<Particle>& parts, std::size_t owned,
                                 double length, int bins) {
    std::vector<int64_t> hist(static_cast<std::size_t>(bins), 0);
    for (std::size_t i = 0; i < owned; ++i) {
        const int b = std::clamp(static_cast<int>(parts[i].x[0] / length * bins), 0, bins - 1);
        ++hist[static_cast<std::size_t>(b)];
    }
    return hist;
}

Slabs balanced_slabs(const std::vector<int64_t>& hist, double length, int ranks) {
    Slabs s;
    s.cuts.assign(static_cast<std::size_t>(ranks) + 1, 0.0);
    s.cuts.front() = -std::numeric_limits<double>::infinity();
    s.cuts.back() = std::numeric_limits<double>::infinity();
    const int64_t total = std::accumulate(hist.begin(), hist.end(), int64_t{0});
    const int bins = static_cast<int>(hist.size());
    int64_t running = 0;
    int b = 0;
    for (int r = 1; r < ranks; ++r) {
        const int64_t target = total * r / ranks;
        while (b < bins && running + hist[static_cast<std::size_t>(b)] <= target)
            running += hist[static_cast<std::size_t>(b++)];
        // Cut at the bin edge nearest the target count; never behind the previous cut.
        double cut = length * b / bins;
        if (b < bins && target - running > hist[static_cast<std::size_t>(b)] / 2) {
            running += hist[static_cast<std::size_t>(b++)];
            cut = length * b / bins;
        }
        s.cuts[static_cast<std::size_t>(r)] = std::max(cut, r > 1 ? s.cuts[r - 1] : cut);
    }
    return s;
}

Slabs rebalance(const std::vector<Particle>& parts, std::size_t owned, double length,
                MPI_Comm comm) {
    std::vector<int64_t> hist = x_histogram(parts, owned, length);
    MPI_Allreduce(MPI_IN_PLACE, hist.data(), static_cast<int>(hist.size()), MPI_INT64_T, MPI_SUM,
                  comm);
    return balanced_slabs(hist, length, comm_size(comm));
}

std::size_t migrate(std::vector<Particle>& parts, std::size_t owned, const Slabs& slabs,
                    MPI_Comm comm) {
    const int size = comm_size(comm), me = comm_rank(comm);
    parts.resize(owned);
    if (size == 1) return owned;
    std::vector<int> counts(size, 0), dest(owned);
    for (std::size_t i = 0; i < owned; ++i) {
        dest[i] = slabs.owner(parts[i].x[0]);
        if (dest[i] != me) ++counts[dest[i]];
    }
    std::vector<int> displs(size, 0);
    for (int r = 1; r < size; ++r)
        displs[r] = displs[r - 1] + counts[r - 1];
    std::vector<Particle> send(static_cast<std::size_t>(displs[size - 1] + counts[size - 1]));
    std::vector<int> fill = displs;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < owned; ++i) {
        if (dest[i] == me)
            parts[kept++] = parts[i];
        else
            send[static_cast<std::size_t>(fill[dest[i]]++)] = parts[i];
    }
    std::vector<Particle> recv;
    std::vector<int> rc, rd;
    alltoallv_particles(send, counts, recv, rc, rd, comm);
    parts.resize(kept);
    parts.insert(parts.end(), recv.begin(), recv.end());
    return parts.size();
}

GhostPlan exchange_ghosts(std::vector<Particle>& parts, std::size_t owned, const Slabs& slabs,
                          double width, double period, MPI_Comm comm) {
    const int size = comm_size(comm), me = comm_rank(comm);
    GhostPlan plan;
    plan.period = period;
    parts.resize(owned);
    plan.send_counts.assign(size, 0);
    plan.send_displs.assign(size, 0);
    if (size == 1 && period <= 0.0) {
        plan.recv_counts.assign(size, 0);
        plan.recv_displs.assign(size, 0);
        return plan;
    }
    // Rank r needs every particle within `width` of its slab (any rank, not only neighbours:
    // slabs may be thinner than the ghost layer), and along a periodic z the images within
    // `width` of the box's faces: z + period of those near z = 0, z - period of those near the
    // far face. A particle is never its own rank's ghost, its image may be.
    const int shifts = period > 0.0 ? 3 : 1;
    for (int r = 0; r < size; ++r) {
        plan.send_displs[r] = static_cast<int>(plan.send_index.size());
        const double lo = slabs.cuts[r] - width, hi = slabs.cuts[r + 1] + width;
        for (int k = 0; k < shifts; ++k) {
            const signed char shift = k == 0 ? 0 : k == 1 ? 1 : -1;
            if (shift == 0 && r == me) continue;
            for (std::size_t i = 0; i < owned; ++i) {
                const double* x = parts[i].x;
                if (x[0] < lo || x[0] >= hi) continue;
                if ((shift == 1 && x[2] >= width) || (shift == -1 && x[2] < period - width))
                    continue;
                plan.send_index.push_back(static_cast<int32_t>(i));
                plan.send_shift.push_back(shift);
            }
        }
        plan.send_counts[r] = static_cast<int>(plan.send_index.size()) - plan.send_displs[r];
    }
    std::vector<Particle> recv;
    alltoallv_particles(pack_ghosts(parts, plan), plan.send_counts, recv, plan.recv_counts,
                        plan.recv_displs, comm);
    plan.ghosts = recv.size();
    parts.insert(parts.end(), recv.begin(), recv.end());

    // What the receiver knows of its ghosts: the owner from the segment, the owner's index and
    // the image flag as the sender's plan has them (two int32 per ghost, once per build).
    std::vector<int32_t> send_meta(2 * plan.send_index.size()), recv_meta(2 * plan.ghosts);
    for (std::size_t s = 0; s < plan.send_index.size(); ++s) {
        send_meta[2 * s] = plan.send_index[s];
        send_meta[2 * s + 1] = plan.send_shift[s] != 0;
    }
    std::vector<int> sc(size), sd(size), rc(size), rd(size);
    for (int r = 0; r < size; ++r) {
        sc[r] = 2 * plan.send_counts[r];
        sd[r] = 2 * plan.send_displs[r];
        rc[r] = 2 * plan.recv_counts[r];
        rd[r] = 2 * plan.recv_displs[r];
    }
    MPI_Alltoallv(send_meta.data(), sc.data(), sd.data(), MPI_INT32_T, recv_meta.data(), rc.data(),
                  rd.data(), MPI_INT32_T, comm);
    plan.owner.resize(plan.ghosts);
    plan.owner_index.resize(plan.ghosts);
    plan.periodic.resize(plan.ghosts);
    for (int r = 0; r < size; ++r)
        for (int g = plan.recv_displs[r]; g < plan.recv_displs[r] + plan.recv_counts[r]; ++g) {
            const std::size_t u = static_cast<std::size_t>(g);
            plan.owner[u] = r;
            plan.owner_index[u] = recv_meta[2 * u];
            plan.periodic[u] = recv_meta[2 * u + 1];
        }
    return plan;
}

void refresh_ghosts(std::vector<Particle>& parts, std::size_t owned, const GhostPlan& plan,
                    MPI_Comm comm) {
    if (comm_size(comm) == 1 && plan.ghosts == 0) return;
    std::vector<Particle> recv;
    std::vector<int> rc, rd;
    alltoallv_particles(pack_ghosts(parts, plan), plan.send_counts, recv, rc, rd, comm);
    std::copy(recv.begin(), recv.end(), parts.begin() + static_cast<std::ptrdiff_t>(owned));
}

void sort_owned(std::vector<Particle>& parts, std::size_t owned, double cell) {
    auto key = [cell](const Particle& p) {
        const auto c = [&](int a) { return static_cast<int64_t>(std::floor(p.x[a] / cell)); };
        return std::make_tuple(c(0), c(1), c(2), p.id);
    };
    std::sort(parts.begin(), parts.begin() + static_cast<std::ptrdiff_t>(owned),
              [&](const Particle& a, const Particle& b) { return key(a) < key(b); });
}

} // namespace fluidray::mock
