// The zero-copy probes (pointer_source, pointer_sink), created directly by test_nodelet_manager.
#pragma once

#include <string>

#include <boost/shared_ptr.hpp>
#include <nodelet/nodelet.h>

namespace stm_test {
// A probe nodelet for "stereo_terrain_mapping_test/pointer_source" or ".../pointer_sink", null otherwise.
boost::shared_ptr<nodelet::Nodelet> makeProbeNodelet(const std::string& type);
}  // namespace stm_test
