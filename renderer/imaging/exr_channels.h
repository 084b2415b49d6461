// Internal to pbls_imaging: writing arbitrary float channels as one EXR part.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pbls {
class AtomicBatch;
}

namespace pbls::render::detail {

/// Writes `data` (width * height * names.size() floats, interleaved in the
/// order of `names`) as a zip-compressed float EXR with Rec.709
/// chromaticities, atomically (staged in `batch` when given). Each metadata
/// entry becomes the string attribute "pbls:<key>".
void write_exr_channels(const std::string& path, int width, int height, const std::vector<std::string>& names,
                        const std::vector<float>& data, const std::map<std::string, std::string>& metadata,
                        AtomicBatch* batch = nullptr);

/// The EXR attribute prefix of RenderLayers::metadata.
inline constexpr const char* kMetadataPrefix = "pbls:";

}  // namespace pbls::render::detail
