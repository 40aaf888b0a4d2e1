// Where the planner finds its files: the shipped model
// (models/grid-default.pt, with its grid-default.json) and the GloVe cache
// (glove-100d.sgv).  In order:
//
//   1. $SGDB_DATA_DIR, a directory holding models/ and glove-100d.sgv;
//   2. an install: <prefix>/share/sgdb, found from where libsgdb_planner is
//      (so an installed tree can be moved), when that directory exists;
//   3. a build tree: the source checkout it was built from (planner/models/,
//      data/), which is what a developer's build uses.
//
// $SGDB_GLOVE, when set, names the GloVe cache file itself.
#pragma once

#include <filesystem>

namespace sgdb::planner {

struct DataFiles {
  std::filesystem::path models;  // directory of grid-default.pt and the variants' grid-<v>.pt
  std::filesystem::path glove;   // the GloVe cache file
};

DataFiles dataFiles();

}  // namespace sgdb::planner
