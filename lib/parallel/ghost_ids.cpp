// Ghosts by global id: owners register their particles' ids at each id's home rank (a libcuckoo
// table there), holders ask the homes of their ghosts' ids; both are one MPI_Alltoallv each way.
#include "ghost_ids.hpp"
#include "fluidray/error.hpp"
#include "mpi_util.hpp"
#include <libcuckoo/cuckoohash_map.hh>
#include <string>
#include <unordered_map>

namespace fluidray {

namespace {

using detail::check_mpi;
using detail::exchange;

// The rank whose table holds id: a splitmix64 hash of it, so that consecutive ids spread.
int home_of(int64_t id, int size) {
    uint64_t z = static_cast<uint64_t>(id) + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<int>((z ^ (z >> 31)) % static_cast<uint64_t>(size));
}

// An owned particle as registered at its id's home: the id and its index on the owner.
struct Registered {
    int64_t id;
    int64_t index;
};
// Where a particle is: its owner and index there (rank -1: no rank owns the id).
struct Place {
    int32_t rank;
    int32_t index;
};
// At the home of an id owned twice: tells one owner about the other.
struct Twice {
    int64_t index; // the owned index of the owner told
    int64_t id;
    int32_t other_rank;
    int32_t other_index;
};

using Table = libcuckoo::cuckoohash_map<int64_t, Place>;

// Owners register (id, index) at the homes; each home fills its table and tells both owners of
// an id owned twice, which then fail. Collective.
void register_owned(const ParticleFrame& f, const Communicator& comm, Table& table,
                    uint64_t& bytes) {
    const auto us = static_cast<std::size_t>(comm.size);
    std::vector<std::vector<Registered>> out(us);
    for (std::size_t i = 0; i < f.count; ++i) {
        const int64_t id = f.particle_id.get_int(i);
        out[static_cast<std::size_t>(home_of(id, comm.size))].push_back(
            {id, static_cast<int64_t>(i)});
    }
    for (const auto& o : out)
        bytes += o.size() * sizeof(Registered);
    const auto got = exchange(out, comm, "MPI_Alltoallv of particle ids");
    std::size_t total = 0;
    for (const auto& g : got)
        total += g.size();
    table.reserve(total);
    std::vector<std::vector<Twice>> twice(us);
    for (int q = 0; q < comm.size; ++q)
        for (const Registered& r : got[static_cast<std::size_t>(q)]) {
            const Place here{q, static_cast<int32_t>(r.index)};
            Place first{};
            if (table.insert(r.id, here)) continue;
            table.find(r.id, first);
            twice[static_cast<std::size_t>(q)].push_back({r.index, r.id, first.rank, first.index});
            twice[static_cast<std::size_t>(first.rank)].push_back(
                {first.index, r.id, here.rank, here.index});
        }
    int mine = 0, any = 0;
    for (const auto& t : twice)
        mine = mine || !t.empty();
    check_mpi(MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, comm.comm),
              "MPI_Allreduce of repeated particle ids");
    if (!any) return;
    const auto told = exchange(twice, comm, "MPI_Alltoallv of repeated particle ids");
    all_or_none(comm, [&] {
        for (const auto& t : told)
            for (const Twice& w : t)
                throw Error(Stage::Input,
                            "particle_id is " + std::to_string(w.id) + " at particle " +
                                std::to_string(w.index) + ", but rank " +
                                std::to_string(w.other_rank) + " owns particle " +
                                std::to_string(w.other_index) +
                                " with that id too: ids are distinct over all ranks' owned "
                                "particles");
    });
}

} // namespace

GhostOwnersFromIds::GhostOwnersFromIds(const ParticleFrame& local, const Communicator& comm,
                                       const std::function<std::size_t(std::size_t)>& names)
    : frame_(local) {
    if (!comm.parallel()) return;
    // [0]: this rank needs its ghosts' owners from ids; [1]: it owns particles without ids.
    int mine[2] = {local.ghost_count > 0 && local.ghost_owner.empty() && !local.particle_id.empty(),
                   local.count > 0 && local.particle_id.empty()};
    int all[2] = {0, 0};
    check_mpi(MPI_Allreduce(mine, all, 2, MPI_INT, MPI_MAX, comm.comm),
              "MPI_Allreduce of the particle id layout");
    if (!all[0] || all[1]) return;
    resolve(local, comm, names);
    resolved_ = true;
}

void GhostOwnersFromIds::resolve(const ParticleFrame& f, const Communicator& comm,
                                 const std::function<std::size_t(std::size_t)>& names) {
    Table table;
    register_owned(f, comm, table, bytes_);

    // Holders ask the homes of their ghosts' ids (ranks that name owners ask nothing).
    const auto us = static_cast<std::size_t>(comm.size);
    const bool ask = f.ghost_owner.empty() && !f.particle_id.empty();
    std::vector<std::vector<int64_t>> question(us);
    std::vector<std::vector<uint32_t>> asked(us); // the ghost of each question
    for (std::size_t g = 0; ask && g < f.ghost_count; ++g) {
        const int64_t id = f.particle_id.get_int(f.count + g);
        const auto q = static_cast<std::size_t>(home_of(id, comm.size));
        question[q].push_back(id);
        asked[q].push_back(static_cast<uint32_t>(g));
        bytes_ += sizeof(int64_t);
    }
    const auto questions = exchange(question, comm, "MPI_Alltoallv of ghost ids");
    std::vector<std::vector<Place>> answer(us);
    for (std::size_t q = 0; q < us; ++q)
        for (int64_t id : questions[q]) {
            Place p{-1, -1};
            table.find(id, p);
            answer[q].push_back(p);
            bytes_ += sizeof(Place);
        }
    const auto answers = exchange(answer, comm, "MPI_Alltoallv of ghost owners");
    if (!ask) return;

    auto which = [&](std::size_t g) {
        const std::size_t at = names ? names(g) : f.count + g;
        return "ghost " + std::to_string(at - f.count) + " (frame index " + std::to_string(at) +
               ")";
    };
    owner_.assign(f.ghost_count, -1);
    owner_index_.assign(f.ghost_count, -1);
    all_or_none(comm, [&] {
        std::unordered_map<int64_t, std::size_t> seen; // id -> ghost
        seen.reserve(f.ghost_count);
        for (std::size_t q = 0; q < us; ++q)
            for (std::size_t k = 0; k < asked[q].size(); ++k) {
                const std::size_t g = asked[q][k];
                const Place p = answers[q][k];
                const std::string id = std::to_string(question[q][k]);
                if (p.rank < 0)
                    throw Error(Stage::Input, "particle_id is " + id + " at " + which(g) +
                                                  ", but no rank owns a particle with that id");
                if (p.rank == comm.rank)
                    throw Error(Stage::Input,
                                "particle_id is " + id + " at " + which(g) +
                                    ", the id of owned particle " + std::to_string(p.index) +
                                    " of this rank, but the ghost is not marked periodic");
                const auto [at, fresh] = seen.emplace(question[q][k], g);
                if (!fresh)
                    throw Error(Stage::Input, "particle_id is " + id + " at " + which(at->second) +
                                                  " and at " + which(g) +
                                                  ": two ghosts are one particle of rank " +
                                                  std::to_string(p.rank) + ", it would count twice");
                owner_[g] = p.rank;
                owner_index_[g] = p.index;
            }
    });
    frame_.ghost_owner = ArrayView::of(owner_.data());
    frame_.ghost_owner_index = ArrayView::of(owner_index_.data());
}

} // namespace fluidray
