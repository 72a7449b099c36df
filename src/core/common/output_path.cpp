#include "stereo_terrain_mapping/core/common/output_path.h"

#include <filesystem>
#include <system_error>

namespace stm {

namespace fs = std::filesystem;

bool resolveOutputPath(const std::string& output_dir, const std::string& filename, std::string* path,
                       std::string* why) {
  if (output_dir.empty()) {
    *why = "no output folder is configured (parameter output_dir)";
    return false;
  }
  if (filename.empty()) {
    *why = "empty file name";
    return false;
  }
  const fs::path name(filename);
  if (name.is_absolute()) {
    *why = "'" + filename + "' is absolute; give a name relative to the output folder " + output_dir;
    return false;
  }
  for (const fs::path& part : name)
    if (part == "..") {
      *why = "'" + filename + "' climbs out of the output folder with ..";
      return false;
    }
  std::error_code ec;
  fs::create_directories(fs::path(output_dir) / name.parent_path(), ec);
  if (ec) {
    *why = "cannot create " + (fs::path(output_dir) / name.parent_path()).string() + ": " + ec.message();
    return false;
  }
  const fs::path root = fs::weakly_canonical(fs::absolute(output_dir), ec);
  const fs::path full = fs::weakly_canonical(fs::absolute(fs::path(output_dir) / name), ec);
  if (ec) {
    *why = "cannot resolve " + filename + ": " + ec.message();
    return false;
  }
  // A symbolic link inside the folder may still point elsewhere: compare the resolved paths.
  auto r = root.begin();
  auto f = full.begin();
  for (; r != root.end(); ++r, ++f)
    if (f == full.end() || *r != *f) {
      *why = "'" + filename + "' resolves to " + full.string() + ", outside the output folder " + root.string();
      return false;
    }
  *path = full.string();
  return true;
}

}  // namespace stm
