// Files a node writes on request (a service call names them) go only inside one configured folder: a
// caller must not be able to overwrite /etc/passwd or the robot's calibration through a service.
#pragma once

#include <string>

namespace stm {

// Resolves `filename` inside `output_dir`. Refuses (returns false, with why) an empty output_dir, an
// absolute filename, any ".." component, and a result that leaves output_dir after symbolic links are
// followed. On success *path is absolute and its parent folder exists (created if needed).
bool resolveOutputPath(const std::string& output_dir, const std::string& filename, std::string* path,
                       std::string* why);

}  // namespace stm
