// The only C++ in the simulator: octomap::OcTree behind the C API of
// octomap_c.h. Every entry point catches everything so that no exception
// unwinds into C frames.
#include "memtirl/sim/octomap_c.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>

struct sim_octomap {
    explicit sim_octomap(double res) : tree(res) {}
    octomap::OcTree tree;
};

extern "C" {

sim_octomap_t *sim_octomap_create(double resolution)
{
    if (!(resolution > 0.0) || !std::isfinite(resolution))
        return nullptr;
    try {
        return std::make_unique<sim_octomap>(resolution).release();
    } catch (...) {
        return nullptr;
    }
}

void sim_octomap_destroy(sim_octomap_t *m)
{
    std::unique_ptr<sim_octomap> owned(m);
}

void sim_octomap_clear(sim_octomap_t *m)
{
    if (m)
        m->tree.clear();
}

double sim_octomap_resolution(const sim_octomap_t *m)
{
    return m ? m->tree.getResolution() : 0.0;
}

int sim_octomap_insert_hits(sim_octomap_t *m, const double *pts, int n)
{
    if (!m || (n > 0 && !pts) || n < 0)
        return -1;
    try {
        octomap::KeySet keys;
        for (int i = 0; i < n; ++i) {
            octomap::OcTreeKey key;
            if (m->tree.coordToKeyChecked(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2], key))
                keys.insert(key);
        }
        // One update per distinct voxel: a depth image hits most surface
        // voxels several times and repeated updates would only saturate.
        for (const auto &key : keys)
            m->tree.updateNode(key, true, true);
        m->tree.updateInnerOccupancy();
        m->tree.prune();
        return 0;
    } catch (...) {
        return -1;
    }
}

size_t sim_octomap_num_leaves(const sim_octomap_t *m)
{
    return m ? m->tree.getNumLeafNodes() : 0;
}

int sim_octomap_is_occupied(const sim_octomap_t *m, double x, double y, double z)
{
    if (!m)
        return 0;
    try {
        const octomap::OcTreeNode *node = m->tree.search(x, y, z);
        return node && m->tree.isNodeOccupied(node) ? 1 : 0;
    } catch (...) {
        return 0;
    }
}

double sim_octomap_max_z_near_segment(const sim_octomap_t *m, double x0, double y0, double x1,
                                      double y1, double radius, double z_lo, double z_hi)
{
    double best = -1e9;
    if (!m || m->tree.size() == 0)
        return best;
    try {
        octomap::point3d lo(static_cast<float>(std::min(x0, x1) - radius),
                            static_cast<float>(std::min(y0, y1) - radius),
                            static_cast<float>(z_lo));
        octomap::point3d hi(static_cast<float>(std::max(x0, x1) + radius),
                            static_cast<float>(std::max(y0, y1) + radius),
                            static_cast<float>(z_hi));
        const double dx = x1 - x0, dy = y1 - y0;
        const double len2 = dx * dx + dy * dy;
        for (auto it = m->tree.begin_leafs_bbx(lo, hi), end = m->tree.end_leafs_bbx(); it != end;
             ++it) {
            if (!m->tree.isNodeOccupied(*it))
                continue;
            const double px = it.getX(), py = it.getY();
            double t = len2 > 0.0 ? ((px - x0) * dx + (py - y0) * dy) / len2 : 0.0;
            t = std::clamp(t, 0.0, 1.0);
            const double ex = x0 + t * dx - px, ey = y0 + t * dy - py;
            // A pruned leaf can be larger than one voxel: widen by its half size.
            const double half = 0.5 * it.getSize();
            if (std::sqrt(ex * ex + ey * ey) > radius + half)
                continue;
            best = std::max(best, it.getZ() + half);
        }
    } catch (...) {
        return best;
    }
    return best;
}

int sim_octomap_write(const sim_octomap_t *m, uint8_t *buf, size_t cap, size_t *len)
{
    if (!m || !buf || !len)
        return -1;
    try {
        std::stringstream ss;
        if (!m->tree.writeBinaryConst(ss))
            return -1;
        const std::string s = ss.str();
        *len = s.size();
        if (s.size() > cap)
            return -1;
        std::memcpy(buf, s.data(), s.size());
        return 0;
    } catch (...) {
        return -1;
    }
}

int sim_octomap_read(sim_octomap_t *m, const uint8_t *buf, size_t len)
{
    if (!m || (!buf && len))
        return -1;
    try {
        std::stringstream ss(std::string(reinterpret_cast<const char *>(buf), len));
        return m->tree.readBinary(ss) ? 0 : -1;
    } catch (...) {
        return -1;
    }
}

int sim_octomap_write_file(const sim_octomap_t *m, const char *path)
{
    if (!m || !path)
        return -1;
    try {
        return m->tree.writeBinaryConst(std::string(path)) ? 0 : -1;
    } catch (...) {
        return -1;
    }
}

} // extern "C"
