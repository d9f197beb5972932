// make_map: writes a small OctoMap (.bt) from a YAML list of solids (boxes, cylinders, spheres, walls).
// Usage: make_map <spec.yaml> <out.bt>      (see maps/paper_lab.yaml for the format)
#include "pf_tracker/core/map/map_builder.hpp"

#include <octomap/OcTree.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <spec.yaml> <out.bt>\n", argv[0]);
    return 2;
  }
  try {
    const auto spec = pf_tracker::loadMapBuilderSpec(argv[1]);
    auto tree = pf_tracker::buildOctree(spec);
    pf_tracker::writeOctomapBinary(*tree, argv[2]);
    double x0, y0, z0, x1, y1, z1;
    tree->getMetricMin(x0, y0, z0);
    tree->getMetricMax(x1, y1, z1);
    std::printf("make_map: wrote %s: %zu solids, resolution %.3f m, %zu leaves, bbox (%.2f %.2f %.2f)-(%.2f %.2f %.2f)\n",
                argv[2], spec.solids.size(), spec.resolution_m, tree->getNumLeafNodes(), x0, y0, z0, x1, y1, z1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_map: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
