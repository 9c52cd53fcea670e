// Halo construction by owned bounds and the owner-to-copy refresh (MPI_Alltoallv).
#include "halo.hpp"
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "mpi_util.hpp"
#include <algorithm>
#include <cmath>
#include <limits>

namespace fluidray {

namespace {

using detail::check_mpi;
using detail::displacements;
[[noreturn]] void fail(const std::string& m) {
    detail::parallel_fail(m);
}
void check(int rc, const char* what) {
    check_mpi(rc, what);
}

int to_int(std::size_t v, const char* what) {
    if (v > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        fail(std::string(what) + ": more values than one MPI call can carry");
    return static_cast<int>(v);
}

// Distance from p to the box [lo, hi]; +inf for an empty box.
double box_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi) {
    if (!(lo.x() <= hi.x())) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    return d.norm();
}

enum Field {
    Count,
    HasV,
    HasH,
    HasKind,
    HasAttr,
    AttrComps,
    ConstH,
    HSum,
    HMax,
    Lo,
    Hi = Lo + 3,
    Fields = Hi + 3
};

} // namespace

GlobalFrameInfo global_frame_info(const ParticleFrame& local, const std::string& attribute,
                                  const Communicator& comm) {
    const std::size_t n = local.count;
    const NamedArray* attr = attribute.empty() ? nullptr : local.find_attribute(attribute);
    double mine[Fields];
    mine[Count] = static_cast<double>(n);
    mine[HasV] = !local.velocity.empty();
    mine[HasH] = !local.smoothing_length.empty();
    mine[HasKind] = !local.kind.empty();
    mine[HasAttr] = attr != nullptr;
    mine[AttrComps] = attr ? attr->view.components : 1;
    mine[ConstH] = local.constant_h;
    double hs = 0.0, hm = 0.0;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        const double h = local.h(i);
        hs += h;
        hm = std::max(hm, h);
        const Eigen::Vector3d p = local.position.vec3(i);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    mine[HSum] = hs;
    mine[HMax] = hm;
    for (int c = 0; c < 3; ++c)
        mine[Lo + c] = lo[c], mine[Hi + c] = hi[c];

    const int size = comm.mpi ? comm.size : 1;
    std::vector<double> table(static_cast<std::size_t>(size) * Fields);
    if (comm.mpi)
        check(MPI_Allgather(mine, Fields, MPI_DOUBLE, table.data(), Fields, MPI_DOUBLE, comm.comm),
              "MPI_Allgather of the frame layout");
    else
        std::copy(mine, mine + Fields, table.begin());

    GlobalFrameInfo g;
    g.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    g.hi = -g.lo;
    int reference = -1;
    const char* names[] = {"", "velocity", "smoothing_length", "kind", "attribute"};
    g.rank_counts.assign(static_cast<std::size_t>(size), 0);
    for (int r = 0; r < size; ++r) {
        const double* t = &table[static_cast<std::size_t>(r) * Fields];
        g.rank_counts[static_cast<std::size_t>(r)] = static_cast<std::size_t>(t[Count]);
        if (t[Count] == 0) continue;
        g.particles += static_cast<std::size_t>(t[Count]);
        g.h_sum += t[HSum];
        g.h_max = std::max(g.h_max, t[HMax]);
        for (int c = 0; c < 3; ++c) {
            g.lo[c] = std::min(g.lo[c], t[Lo + c]);
            g.hi[c] = std::max(g.hi[c], t[Hi + c]);
        }
        if (reference < 0) {
            reference = r;
            continue;
        }
        const double* ref = &table[static_cast<std::size_t>(reference) * Fields];
        for (int k = HasV; k <= HasAttr; ++k)
            if (t[k] != ref[k])
                fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                     " disagree on passing '" + (k == HasAttr ? attribute : std::string(names[k])) +
                     "'");
        if (t[AttrComps] != ref[AttrComps])
            fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                 " pass attribute '" + attribute + "' with different component counts");
        if (ref[HasH] == 0 && t[ConstH] != ref[ConstH])
            fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                 " pass different constant_h without a smoothing_length array");
    }
    if (reference >= 0) {
        const double* ref = &table[static_cast<std::size_t>(reference) * Fields];
        g.has_velocity = ref[HasV] != 0;
        g.has_h = ref[HasH] != 0;
        g.has_kind = ref[HasKind] != 0;
        g.has_attribute = ref[HasAttr] != 0;
        g.attribute_components = static_cast<int>(ref[AttrComps]);
        g.constant_h = ref[ConstH];
    }
    return g;
}

HaloFrame build_halo(const ParticleFrame& local, const std::string& attribute,
                     const GlobalFrameInfo& info, double width, const Communicator& comm) {
    Stopwatch watch;
    const std::size_t n = local.count;
    const int size = comm.mpi ? comm.size : 1, rank = comm.mpi ? comm.rank : 0;
    const NamedArray* attr = attribute.empty() ? nullptr : local.find_attribute(attribute);
    const int comps = info.attribute_components;
    const int rec = 3 + (info.has_velocity ? 3 : 0) + (info.has_h ? 1 : 0) +
                    (info.has_kind ? 1 : 0) + (info.has_attribute ? comps : 0);

    // Every particle as a record of doubles (exact for float, double and int32 kinds).
    auto pack_record = [&](std::size_t i, double* o) {
        for (int c = 0; c < 3; ++c)
            *o++ = local.position.get(i, c);
        if (info.has_velocity)
            for (int c = 0; c < 3; ++c)
                *o++ = local.velocity.get(i, c);
        if (info.has_h) *o++ = local.smoothing_length.get(i);
        if (info.has_kind) *o++ = static_cast<double>(local.kind.get_int(i));
        if (info.has_attribute)
            for (int c = 0; c < comps; ++c)
                *o++ = attr ? attr->view.get(i, c) : 0.0;
    };

    // 1. Owned bounds of every rank.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d p = local.position.vec3(i);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    double box[6] = {lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()};
    std::vector<double> boxes(static_cast<std::size_t>(size) * 6);
    if (comm.mpi)
        check(MPI_Allgather(box, 6, MPI_DOUBLE, boxes.data(), 6, MPI_DOUBLE, comm.comm),
              "MPI_Allgather of owned bounds");
    else
        std::copy(box, box + 6, boxes.begin());

    // 2. What goes where.
    HaloFrame hf;
    hf.count = n;
    hf.send.assign(static_cast<std::size_t>(size), {});
    for (int q = 0; q < size; ++q) {
        if (q == rank) continue;
        const double* b = &boxes[static_cast<std::size_t>(q) * 6];
        const Eigen::Vector3d qlo(b[0], b[1], b[2]), qhi(b[3], b[4], b[5]);
        auto& s = hf.send[static_cast<std::size_t>(q)];
        for (std::size_t i = 0; i < n; ++i)
            if (box_distance(local.position.vec3(i), qlo, qhi) <= width)
                s.push_back(static_cast<uint32_t>(i));
    }
    std::vector<int> send_n(static_cast<std::size_t>(size)),
        recv_n(static_cast<std::size_t>(size), 0);
    for (int q = 0; q < size; ++q)
        send_n[static_cast<std::size_t>(q)] =
            to_int(hf.send[static_cast<std::size_t>(q)].size(), "halo");
    if (comm.mpi)
        check(MPI_Alltoall(send_n.data(), 1, MPI_INT, recv_n.data(), 1, MPI_INT, comm.comm),
              "MPI_Alltoall of halo counts");
    hf.recv_begin.assign(static_cast<std::size_t>(size), 0);
    hf.recv_count.assign(static_cast<std::size_t>(size), 0);
    for (int q = 0; q < size; ++q) {
        hf.recv_begin[static_cast<std::size_t>(q)] = hf.halo;
        hf.recv_count[static_cast<std::size_t>(q)] =
            static_cast<std::size_t>(recv_n[static_cast<std::size_t>(q)]);
        hf.halo += hf.recv_count[static_cast<std::size_t>(q)];
    }

    // 3. Records: owned ones copied, halo ones exchanged.
    const std::size_t total = n + hf.halo;
    std::vector<double> records(total * static_cast<std::size_t>(rec));
    for (std::size_t i = 0; i < n; ++i)
        pack_record(i, &records[i * rec]);
    if (comm.mpi && size > 1) {
        std::vector<int> sc(static_cast<std::size_t>(size)), rc(static_cast<std::size_t>(size));
        std::size_t nsend = 0;
        for (int q = 0; q < size; ++q) {
            sc[static_cast<std::size_t>(q)] =
                to_int(static_cast<std::size_t>(send_n[static_cast<std::size_t>(q)]) * rec,
                       "halo records");
            rc[static_cast<std::size_t>(q)] =
                to_int(static_cast<std::size_t>(recv_n[static_cast<std::size_t>(q)]) * rec,
                       "halo records");
            nsend += hf.send[static_cast<std::size_t>(q)].size();
        }
        std::vector<double> out(nsend * static_cast<std::size_t>(rec));
        std::size_t k = 0;
        for (int q = 0; q < size; ++q)
            for (uint32_t i : hf.send[static_cast<std::size_t>(q)])
                pack_record(i, &out[(k++) * rec]);
        const std::vector<int> sd = displacements(sc), rd = displacements(rc);
        check(MPI_Alltoallv(out.data(), sc.data(), sd.data(), MPI_DOUBLE, records.data() + n * rec,
                            rc.data(), rd.data(), MPI_DOUBLE, comm.comm),
              "MPI_Alltoallv of halo particles");
    }

    // 4. Unpack into arrays.
    hf.position.resize(total * 3);
    if (info.has_velocity) hf.velocity.resize(total * 3);
    if (info.has_h) hf.smoothing_length.resize(total);
    if (info.has_kind) hf.kind.resize(total);
    hf.constant_h = info.constant_h;
    if (info.has_attribute) {
        hf.attribute_name = attr ? attr->name : attribute;
        hf.attribute_components = comps;
        hf.attribute.resize(total * static_cast<std::size_t>(comps));
    }
    for (std::size_t i = 0; i < total; ++i) {
        const double* r = &records[i * rec];
        for (int c = 0; c < 3; ++c)
            hf.position[i * 3 + c] = *r++;
        if (info.has_velocity)
            for (int c = 0; c < 3; ++c)
                hf.velocity[i * 3 + c] = *r++;
        if (info.has_h) hf.smoothing_length[i] = *r++;
        if (info.has_kind) hf.kind[i] = static_cast<int32_t>(*r++);
        if (info.has_attribute)
            for (int c = 0; c < comps; ++c)
                hf.attribute[i * comps + c] = *r++;
    }
    hf.exchange_s = watch.seconds();
    return hf;
}

void halo_update(const HaloFrame& hf, std::size_t bytes,
                 const std::function<void(std::size_t, unsigned char*)>& pack,
                 const std::function<void(std::size_t, const unsigned char*)>& unpack,
                 const Communicator& comm) {
    if (!comm.parallel() || bytes == 0) return;
    const int size = comm.size;
    std::vector<int> sc(static_cast<std::size_t>(size)), rc(static_cast<std::size_t>(size));
    std::size_t nsend = 0;
    for (int q = 0; q < size; ++q) {
        sc[static_cast<std::size_t>(q)] =
            to_int(hf.send[static_cast<std::size_t>(q)].size() * bytes, "halo update");
        rc[static_cast<std::size_t>(q)] =
            to_int(hf.recv_count[static_cast<std::size_t>(q)] * bytes, "halo update");
        nsend += hf.send[static_cast<std::size_t>(q)].size();
    }
    std::vector<unsigned char> out(nsend * bytes), in(hf.halo * bytes);
    std::size_t k = 0;
    for (int q = 0; q < size; ++q)
        for (uint32_t f : hf.send[static_cast<std::size_t>(q)])
            pack(f, &out[(k++) * bytes]);
    const std::vector<int> sd = displacements(sc), rd = displacements(rc);
    check(MPI_Alltoallv(out.data(), sc.data(), sd.data(), MPI_BYTE, in.data(), rc.data(), rd.data(),
                        MPI_BYTE, comm.comm),
          "MPI_Alltoallv of halo values");
    for (std::size_t h = 0; h < hf.halo; ++h)
        unpack(hf.count + h, &in[h * bytes]);
}

} // namespace fluidray
