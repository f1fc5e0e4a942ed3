#include "popup/design_painting.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "popup/design_file.h"
#include "popup/error.h"
#include "popup/output_file.h"

namespace popup {

namespace {

TextureFile texture_entry(const FaceTexture& f, const std::string& path) {
  return {f.patch, f.face, path, f.origin_mm, Vec2(f.image.cols * f.mm_per_px, f.image.rows * f.mm_per_px)};
}

}  // namespace

PaintedDesign paint_design_file(const std::string& design_path, const std::string& out_path,
                                const PaintOptions& options) {
  check_output_path(out_path, "design file");
  Design design = read_design(design_path);
  if (!design.source || !design.target)
    throw Error(design_path + ": the design has no pictures to paint from (popup-book solve makes one)");
  const std::filesystem::path design_dir = std::filesystem::absolute(design_path).parent_path();
  const auto [source, target] = design_pictures(design, design_dir.string());
  const std::vector<FaceTexture> faces = paint_faces(design.mechanism, source, target, options);

  const std::filesystem::path out = std::filesystem::absolute(out_path);
  const std::string folder_name = out.stem().string() + "_textures";
  const std::filesystem::path folder = out.parent_path() / folder_name;
  // The one folder paint makes: its own, beside the design it writes.
  std::error_code ec;
  std::filesystem::create_directory(folder, ec);
  if (ec) throw Error("cannot make the texture folder '" + folder.string() + "': " + ec.message());
  auto write = [&](const FaceTexture& f, const std::string& name) {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", f.image, png)) throw Error("cannot encode the texture '" + name + "' as PNG");
    write_output_file((folder / name).string(), "texture", std::string(png.begin(), png.end()));
    design.textures.push_back(texture_entry(f, folder_name + "/" + name));
  };
  design.textures.clear();
  for (const FaceTexture& f : faces)
    write(f, "patch" + std::to_string(f.patch) + (f.face > 0 ? "_front.png" : "_back.png"));
  write(paint_page(design.mechanism, source, target, design.page_width_mm, design.page_height_mm, options),
        "page.png");
  write_design(design, out.string());
  return {static_cast<int>(faces.size()), folder.string()};
}

}  // namespace popup
