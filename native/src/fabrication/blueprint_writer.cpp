#include "popup/blueprint_writer.h"

#include <cairo-pdf.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "popup/error.h"
#include "popup/output_file.h"

namespace popup {
namespace {

constexpr double kPointsPerMm = 72.0 / 25.4;

struct Colour {
  double r = 0, g = 0, b = 0;
};
const Colour kBlack{0, 0, 0};
const Colour kMountain{0.82, 0.1, 0.1};
const Colour kValley{0.1, 0.3, 0.85};
const Colour kGlue{0.82, 0.82, 0.82};
const Colour kTabFill{0.95, 0.95, 0.95};
const Colour kGrey{0.45, 0.45, 0.45};
const Colour kFaint{0.72, 0.72, 0.72};

struct Style {
  Colour stroke = kBlack;
  double width = 0.0;          // 0: no stroke
  std::vector<double> dash;    // mm on, off, ...
  bool filled = false;
  Colour fill;
};

enum class Layer { Cut, Fold, Print };
const char* layer_name(Layer layer) { return layer == Layer::Cut ? "cut" : layer == Layer::Fold ? "fold" : "print"; }

// What a sheet is drawn with; the PDF and the SVG each implement it.
class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void path(Layer layer, const std::vector<Vec2>& points, bool closed, const Style& style) = 0;
  // `anchor`: 0 the text starts at `at`, 0.5 is centred on it, 1 ends there.
  virtual void text(const Vec2& at, const std::string& text, double size_mm, double anchor, bool bold,
                    const Colour& colour) = 0;
  // A BGRA image whose pixel (col, row) corner maps to the sheet by `to_sheet`, clipped.
  virtual void image(const cv::Mat& bgra, const Affine2& to_sheet, const Polygon2& clip) = 0;
  virtual void next_page() = 0;
};

// --- PDF -------------------------------------------------------------------

class PdfCanvas : public Canvas {
 public:
  PdfCanvas(const std::string& path, double width_mm, double height_mm) : path_(path), file_(path, "PDF") {
    surface_ = cairo_pdf_surface_create_for_stream(write_to_file, this, width_mm * kPointsPerMm,
                                                   height_mm * kPointsPerMm);
    cr_ = cairo_create(surface_);
    check();
    cairo_scale(cr_, kPointsPerMm, kPointsPerMm);  // draw in millimetres
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
  }
  ~PdfCanvas() override {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  void finish() {
    cairo_show_page(cr_);
    cairo_surface_finish(surface_);
    check();
    file_.commit();
  }
  void path(Layer, const std::vector<Vec2>& points, bool closed, const Style& style) override {
    if (points.empty()) return;
    cairo_new_path(cr_);
    cairo_move_to(cr_, points[0].x(), points[0].y());
    for (size_t i = 1; i < points.size(); ++i) cairo_line_to(cr_, points[i].x(), points[i].y());
    if (closed) cairo_close_path(cr_);
    if (style.filled) {
      cairo_set_source_rgb(cr_, style.fill.r, style.fill.g, style.fill.b);
      if (style.width > 0) cairo_fill_preserve(cr_); else cairo_fill(cr_);
    }
    if (style.width > 0) {
      cairo_set_source_rgb(cr_, style.stroke.r, style.stroke.g, style.stroke.b);
      cairo_set_line_width(cr_, style.width);
      cairo_set_dash(cr_, style.dash.data(), static_cast<int>(style.dash.size()), 0.0);
      cairo_stroke(cr_);
    }
  }
  void text(const Vec2& at, const std::string& text, double size_mm, double anchor, bool bold,
            const Colour& colour) override {
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size_mm);
    cairo_text_extents_t extents;
    cairo_text_extents(cr_, text.c_str(), &extents);
    cairo_set_source_rgb(cr_, colour.r, colour.g, colour.b);
    cairo_move_to(cr_, at.x() - anchor * extents.x_advance, at.y());
    cairo_show_text(cr_, text.c_str());
    cairo_new_path(cr_);
  }
  void image(const cv::Mat& bgra, const Affine2& to_sheet, const Polygon2& clip) override {
    // cairo wants premultiplied ARGB, which in memory is BGRA on little-endian machines.
    const int stride = cairo_format_stride_for_width(CAIRO_FORMAT_ARGB32, bgra.cols);
    std::vector<unsigned char> data(static_cast<size_t>(stride) * bgra.rows);
    for (int row = 0; row < bgra.rows; ++row)
      for (int col = 0; col < bgra.cols; ++col) {
        const cv::Vec4b p = bgra.at<cv::Vec4b>(row, col);
        unsigned char* q = &data[static_cast<size_t>(row) * stride + 4 * col];
        for (int c = 0; c < 3; ++c) q[c] = static_cast<unsigned char>(p[c] * p[3] / 255);
        q[3] = p[3];
      }
    cairo_surface_t* picture =
        cairo_image_surface_create_for_data(data.data(), CAIRO_FORMAT_ARGB32, bgra.cols, bgra.rows, stride);
    cairo_save(cr_);
    cairo_new_path(cr_);
    cairo_move_to(cr_, clip[0].x(), clip[0].y());
    for (size_t i = 1; i < clip.size(); ++i) cairo_line_to(cr_, clip[i].x(), clip[i].y());
    cairo_close_path(cr_);
    cairo_clip(cr_);
    cairo_matrix_t m;
    cairo_matrix_init(&m, to_sheet.linear(0, 0), to_sheet.linear(1, 0), to_sheet.linear(0, 1), to_sheet.linear(1, 1),
                      to_sheet.offset.x(), to_sheet.offset.y());
    cairo_transform(cr_, &m);
    cairo_set_source_surface(cr_, picture, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr_), CAIRO_FILTER_GOOD);
    cairo_paint(cr_);
    cairo_restore(cr_);
    cairo_surface_finish(picture);  // the PDF has its copy; `data` may go
    cairo_surface_destroy(picture);
  }
  void next_page() override { cairo_show_page(cr_); }

 private:
  void check() const {
    if (!write_error_.empty()) throw Error(write_error_);
    if (cairo_surface_status(surface_) != CAIRO_STATUS_SUCCESS || cairo_status(cr_) != CAIRO_STATUS_SUCCESS)
      throw Error("cannot write PDF '" + path_ + "': " + cairo_status_to_string(cairo_surface_status(surface_)));
  }
  static cairo_status_t write_to_file(void* canvas, const unsigned char* data, unsigned int length) {
    PdfCanvas& self = *static_cast<PdfCanvas*>(canvas);
    try {
      self.file_.write(data, length);
      return CAIRO_STATUS_SUCCESS;
    } catch (const Error& e) {
      self.write_error_ = e.what();  // the system's reason, which cairo's status cannot carry
      return CAIRO_STATUS_WRITE_ERROR;
    }
  }
  std::string path_;
  OutputFile file_;  // the PDF goes in place only once finished
  std::string write_error_;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
};

// --- SVG -------------------------------------------------------------------
// Written by hand rather than through cairo's SVG surface: that surface has
// no notion of layers and turns text into glyph outlines, while cutting
// machine software (and Inkscape) reads named layer groups, which are plain
// XML to write.

std::string number(double v) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(3);
  out << (std::abs(v) < 5e-4 ? 0.0 : v);
  return out.str();
}

std::string hex(const Colour& c) {
  auto byte = [](double v) { return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return buffer;
}

std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | ((i + 1 < bytes.size() ? bytes[i + 1] : 0) << 8) |
                       (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[v & 63] : '=';
  }
  return out;
}

std::string points_attribute(const std::vector<Vec2>& points, bool closed) {
  std::string d;
  for (size_t i = 0; i < points.size(); ++i) d += (i ? " L" : "M") + number(points[i].x()) + " " + number(points[i].y());
  return d + (closed ? " Z" : "");
}

class SvgCanvas : public Canvas {
 public:
  void path(Layer layer, const std::vector<Vec2>& points, bool closed, const Style& style) override {
    if (points.empty()) return;
    std::string e = "<path d=\"" + points_attribute(points, closed) + "\" fill=\"" +
                    (style.filled ? hex(style.fill) : std::string("none")) + "\"";
    if (style.width > 0) {
      e += " stroke=\"" + hex(style.stroke) + "\" stroke-width=\"" + number(style.width) + "\"";
      if (!style.dash.empty()) {
        std::string dash;
        for (double d : style.dash) dash += (dash.empty() ? "" : ",") + number(d);
        e += " stroke-dasharray=\"" + dash + "\"";
      }
    }
    add(layer, e + "/>");
  }
  void text(const Vec2& at, const std::string& text, double size_mm, double anchor, bool bold,
            const Colour& colour) override {
    const char* anchors[3] = {"start", "middle", "end"};
    add(Layer::Print, "<text x=\"" + number(at.x()) + "\" y=\"" + number(at.y()) + "\" font-family=\"sans-serif\" font-size=\"" +
                          number(size_mm) + "\"" + (bold ? " font-weight=\"bold\"" : "") + " text-anchor=\"" +
                          anchors[anchor < 0.25 ? 0 : anchor < 0.75 ? 1 : 2] + "\" fill=\"" + hex(colour) + "\">" +
                          escaped(text) + "</text>");
  }
  void image(const cv::Mat& bgra, const Affine2& to_sheet, const Polygon2& clip) override {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", bgra, png)) throw Error("cannot encode a texture as PNG");
    const std::string id = "clip" + std::to_string(++clips_);
    add(Layer::Print, "<clipPath id=\"" + id + "\"><path d=\"" + points_attribute(clip, true) + "\"/></clipPath>");
    const Eigen::Matrix2d& l = to_sheet.linear;
    add(Layer::Print, "<g clip-path=\"url(#" + id + ")\"><image width=\"" + std::to_string(bgra.cols) + "\" height=\"" +
                          std::to_string(bgra.rows) + "\" preserveAspectRatio=\"none\" transform=\"matrix(" +
                          number(l(0, 0)) + " " + number(l(1, 0)) + " " + number(l(0, 1)) + " " + number(l(1, 1)) + " " +
                          number(to_sheet.offset.x()) + " " + number(to_sheet.offset.y()) +
                          ")\" xlink:href=\"data:image/png;base64," + base64(png) + "\"/></g>");
  }
  void next_page() override { ++page_; }

  void write(const std::string& path, double width_mm, double height_mm, int pages, const std::string& title) const {
    const double gap = 10.0;
    const double total = pages * width_mm + (pages - 1) * gap;
    std::ostringstream out;
    out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        << "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\"\n"
        << "     xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\"\n"
        << "     xmlns:sodipodi=\"http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd\"\n"
        << "     width=\"" << number(total) << "mm\" height=\"" << number(height_mm) << "mm\" viewBox=\"0 0 "
        << number(total) << " " << number(height_mm) << "\">\n"
        << "<title>" << escaped(title) << "</title>\n<sodipodi:namedview id=\"namedview\" inkscape:document-units=\"mm\">\n";
    for (int p = 0; p < pages; ++p)
      out << "  <inkscape:page id=\"sheet" << p + 1 << "\" x=\"" << number(p * (width_mm + gap)) << "\" y=\"0\" width=\""
          << number(width_mm) << "\" height=\"" << number(height_mm) << "\"/>\n";
    out << "</sodipodi:namedview>\n";
    for (Layer layer : {Layer::Print, Layer::Fold, Layer::Cut}) {
      out << "<g inkscape:groupmode=\"layer\" inkscape:label=\"" << layer_name(layer) << "\" id=\"" << layer_name(layer) << "\">\n";
      for (int p = 0; p < pages; ++p) {
        const auto it = content_.find({layer, p});
        out << " <g id=\"" << layer_name(layer) << "-sheet" << p + 1 << "\" transform=\"translate("
            << number(p * (width_mm + gap)) << ",0)\">\n"
            << (it == content_.end() ? "" : it->second) << " </g>\n";
      }
      out << "</g>\n";
    }
    out << "</svg>\n";
    write_output_file(path, "SVG", out.str());
  }

 private:
  void add(Layer layer, const std::string& element) { content_[{layer, page_}] += "  " + element + "\n"; }
  std::map<std::pair<Layer, int>, std::string> content_;
  int page_ = 0;
  int clips_ = 0;
};

// --- what a sheet shows ------------------------------------------------------

// Texture images, read once each and resampled to the print resolution.
class Textures {
 public:
  explicit Textures(int dpi) : dpi_(dpi) {}
  // The image and the map from its pixels to the flat layout.
  template <typename Textured>
  const cv::Mat& get(const Textured& face, int part, Affine2& pixel_to_flat) {
    auto it = images_.find(face.texture);
    if (it == images_.end()) {
      cv::Mat image = cv::imread(face.texture, cv::IMREAD_UNCHANGED);
      if (image.empty())
        throw Error("blueprint: the texture '" + face.texture + "' of piece " + std::to_string(part) +
                    " is missing or not an image (run popup-book paint again, or move the design back beside its textures)");
      if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGRA);
      if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2BGRA);
      if (image.depth() != CV_8U) image.convertTo(image, CV_8U, 1.0 / 257.0);
      const double px_per_mm = dpi_ / 25.4;
      const int cols = static_cast<int>(std::ceil(face.texture_size.x() * px_per_mm));
      const int rows = static_cast<int>(std::ceil(face.texture_size.y() * px_per_mm));
      if (cols < image.cols && rows < image.rows) cv::resize(image, image, cv::Size(cols, rows), 0, 0, cv::INTER_AREA);
      it = images_.emplace(face.texture, image).first;
    }
    const cv::Mat& image = it->second;
    pixel_to_flat.linear << face.texture_size.x() / image.cols, 0, 0, -face.texture_size.y() / image.rows;
    pixel_to_flat.offset = face.texture_origin;
    return image;
  }

 private:
  int dpi_;
  std::map<std::string, cv::Mat> images_;
};

Vec2 centre_of(const Polygon2& polygon) {
  // The area centroid, so labels sit inside convex shapes.
  double area = 0;
  Vec2 c = Vec2::Zero();
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % polygon.size()];
    const double w = cross(a, b);
    area += w;
    c += w * (a + b);
  }
  if (std::abs(area) < 1e-9) {
    c = Vec2::Zero();
    for (const Vec2& v : polygon) c += v;
    return c / static_cast<double>(polygon.size());
  }
  return c / (3.0 * area);
}

// A label size that fits inside the polygon's smaller extent, never under
// the smallest text a person reads on paper.
double label_size(const Polygon2& polygon, double largest, double smallest) {
  Eigen::AlignedBox2d box;
  for (const Vec2& v : polygon) box.extend(v);
  return std::clamp(0.45 * box.sizes().minCoeff(), smallest, std::max(smallest, largest));
}

// Where to centre a label of `half` extents over its glue area: the point of
// the area farthest inside it that keeps the label off labels already
// placed and, where it can, off the other areas (overlapping areas would
// otherwise crowd their labels into one spot).
Vec2 label_spot(const Polygon2& area, const Vec2& half, const std::vector<Polygon2>& others,
                const std::vector<Eigen::AlignedBox2d>& taken) {
  Eigen::AlignedBox2d box;
  for (const Vec2& v : area) box.extend(v);
  const double step = std::max(0.5, box.sizes().maxCoeff() / 40.0);
  Vec2 best = centre_of(area);
  double best_score = -1e300;
  for (double x = box.min().x() + 0.5 * step; x < box.max().x(); x += step)
    for (double y = box.min().y() + 0.5 * step; y < box.max().y(); y += step) {
      const Vec2 p(x, y);
      if (!contains(area, p)) continue;
      const Eigen::AlignedBox2d label(p - half, p + half);
      double score = std::min(distance_to_boundary(area, p), half.y() * 2.0);
      for (const Eigen::AlignedBox2d& t : taken)
        if (t.intersects(label)) score -= 1000.0;
      for (const Polygon2& other : others)
        if (contains(other, p)) score -= 10.0;
      if (score > best_score) best_score = score, best = p;
    }
  return best;
}

void draw_tab_label(Canvas& canvas, const GlueTab& tab, const Polygon2& outline, double min_text);
void draw_marks(Canvas& canvas, const std::vector<GlueMark>& all, int side, const Affine2& to_side, double min_text);
void draw_piece_lines(Canvas& canvas, const Piece& piece);

// The caption above a piece is cut away with the waste; its part number
// stays on blank faces and on its tabs.
void draw_piece(Canvas& canvas, const Piece& piece, Textures& textures, double min_text) {
  const std::string part = std::to_string(piece.part);
  for (const PieceFace& face : piece.faces) {
    if (face.texture.empty()) {
      const double size = std::clamp(label_size(face.outline, 8.0, min_text), 3.0, 8.0);
      canvas.text(centre_of(face.outline) + Vec2(0, 0.35 * size), part, size, 0.5, true, kFaint);
      continue;
    }
    Affine2 pixel_to_flat;
    const cv::Mat& image = textures.get(face, piece.part, pixel_to_flat);
    canvas.image(image, face.from_flat * pixel_to_flat, face.outline);
  }
  for (const GlueTab& tab : piece.tabs) {
    Style s;
    s.filled = true;
    s.fill = kTabFill;
    canvas.path(Layer::Print, tab.outline, true, s);
    if (tab.side < 0) continue;  // its face is printed on the sheet's back (duplex)
    if (!tab.texture.empty()) {
      Affine2 pixel_to_flat;
      const cv::Mat& image = textures.get(tab, piece.part, pixel_to_flat);
      canvas.image(image, tab.from_destination * pixel_to_flat, tab.outline);
    }
    draw_tab_label(canvas, tab, tab.outline, min_text);
  }
  draw_marks(canvas, piece.marks, 1, Affine2(), min_text);
  draw_piece_lines(canvas, piece);
}

// The tab names where it goes: its label and the piece it is glued onto.
void draw_tab_label(Canvas& canvas, const GlueTab& tab, const Polygon2& outline, double min_text) {
  const double size = label_size(outline, 3.0, min_text);
  const std::string onto = "onto " + std::to_string(tab.destination_part);
  Eigen::AlignedBox2d box;
  for (const Vec2& v : outline) box.extend(v);
  const bool two_lines = box.sizes().minCoeff() >= 2.0 * size + 1.0;
  const Vec2 at = centre_of(outline) + Vec2(0, two_lines ? -0.1 * size : 0.35 * size);
  if (two_lines) {
    canvas.text(at, tab.label, size, 0.5, true, kGrey);
    canvas.text(at + Vec2(0, 0.9 * size + 0.3), onto, std::max(min_text, 0.8 * size), 0.5, false, kGrey);
  } else {
    canvas.text(at, tab.label + " " + onto, size, 0.5, true, kGrey);
  }
}

// The glue areas printed on one side of the sheet (`side`), mapped there by `to_side`.
void draw_marks(Canvas& canvas, const std::vector<GlueMark>& all, int side, const Affine2& to_side, double min_text) {
  std::vector<GlueMark> marks;
  for (const GlueMark& mark : all)
    if (mark.side == side) {
      marks.push_back(mark);
      Polygon2 outline;
      for (const Vec2& v : mark.outline) outline.push_back(to_side(v));
      marks.back().outline = outline;
    }
  for (const GlueMark& mark : marks) {
    Style s;
    s.filled = !mark.underneath;
    s.fill = kGlue;
    s.width = 0.2;
    s.stroke = kGrey;
    if (mark.underneath) s.dash = std::vector<double>{1.0, 1.0};
    canvas.path(Layer::Print, mark.outline, true, s);
  }
  // A label over every area, each in a spot of its own where areas overlap.
  std::vector<Eigen::AlignedBox2d> taken;
  for (const GlueMark& mark : marks) {
    const double size = label_size(mark.outline, 3.0, min_text);
    const std::string label = mark.label + (mark.underneath ? " under" : "");
    const Vec2 half(0.32 * size * static_cast<double>(label.size()), 0.5 * size);
    std::vector<Polygon2> others;
    for (const GlueMark& other : marks)
      if (&other != &mark) others.push_back(other.outline);
    const Vec2 at = label_spot(mark.outline, half, others, taken);
    taken.emplace_back(at - half, at + half);
    canvas.text(at + Vec2(0, 0.35 * size), label, size, 0.5, true, kBlack);
  }
}

// Registration crosses, flap edges, caption, folds, cuts and slits: the front side only.
void draw_piece_lines(Canvas& canvas, const Piece& piece) {
  for (const Vec2& v : piece.registration) {
    Style s;
    s.width = 0.25;
    s.stroke = kBlack;
    canvas.path(Layer::Print, {v - Vec2(2.5, 0), v + Vec2(2.5, 0)}, false, s);
    canvas.path(Layer::Print, {v - Vec2(0, 2.5), v + Vec2(0, 2.5)}, false, s);
  }
  for (const Segment& edge : piece.flap_edges) {
    Style s;
    s.width = 0.2;
    s.stroke = kGrey;
    s.dash = std::vector<double>{0.4, 0.8};
    canvas.path(Layer::Print, {edge.a, edge.b}, false, s);
  }
  canvas.text(piece.caption_at, std::to_string(piece.part), 3.5, 0.0, true, kBlack);
  canvas.text(piece.caption_at + Vec2(2.4 * static_cast<double>(std::to_string(piece.part).size()) + 1.0, 0), piece.name,
              2.8, 0.0, false, kGrey);
  for (const FoldLine& fold : piece.folds) {
    Style s;
    s.width = 0.3;
    if (fold.kind == FoldKind::Mountain) {
      s.stroke = kMountain;
      s.dash = std::vector<double>{3.0, 1.0, 0.6, 1.0};
    } else {
      s.stroke = kValley;
      s.dash = std::vector<double>{2.0, 1.2};
    }
    canvas.path(Layer::Fold, {fold.line.a, fold.line.b}, false, s);
  }
  Style cut;
  cut.width = 0.3;
  for (const Polygon2& loop : piece.cut) canvas.path(Layer::Cut, loop, true, cut);
  Style slit;
  slit.width = 0.45;
  for (const SlitCut& s : piece.slits) canvas.path(Layer::Cut, {s.line.a, s.line.b}, false, slit);
}

// Duplex: what the back of the sheet shows behind a piece, mirrored across
// the sheet's upright centre line (the paper turned over on its long edge).
void draw_piece_back(Canvas& canvas, const Piece& piece, Textures& textures, double sheet_width, double min_text) {
  Affine2 mirror;
  mirror.linear << -1, 0, 0, 1;
  mirror.offset = Vec2(sheet_width, 0);
  auto at = [&](const Polygon2& polygon) {
    Polygon2 out;
    for (const Vec2& v : polygon) out.push_back(mirror(v));
    return out;
  };
  for (const PieceFace& face : piece.back_side) {
    const Polygon2 outline = at(face.outline);
    if (face.texture.empty()) {
      const double size = std::clamp(label_size(outline, 8.0, min_text), 3.0, 8.0);
      canvas.text(centre_of(outline) + Vec2(0, 0.35 * size), std::to_string(piece.part), size, 0.5, true, kFaint);
      continue;
    }
    Affine2 pixel_to_flat;
    const cv::Mat& image = textures.get(face, piece.part, pixel_to_flat);
    canvas.image(image, mirror * face.from_flat * pixel_to_flat, outline);
  }
  for (const GlueTab& tab : piece.tabs) {
    if (tab.side > 0) continue;
    const Polygon2 outline = at(tab.outline);
    Style s;
    s.filled = true;
    s.fill = kTabFill;
    canvas.path(Layer::Print, outline, true, s);
    if (!tab.texture.empty()) {
      Affine2 pixel_to_flat;
      const cv::Mat& image = textures.get(tab, piece.part, pixel_to_flat);
      canvas.image(image, mirror * tab.from_destination * pixel_to_flat, outline);
    }
    draw_tab_label(canvas, tab, outline, min_text);
  }
  draw_marks(canvas, piece.marks, -1, mirror, min_text);
}

// Crosses in the four corners, at the same places on both sides of a duplex sheet.
void draw_duplex_crosses(Canvas& canvas, const Blueprint& bp) {
  Style s;
  s.width = 0.25;
  s.stroke = kBlack;
  const double in = 0.5 * bp.margin_mm;
  for (const Vec2& v : {Vec2(in, in), Vec2(bp.width_mm - in, in), Vec2(in, bp.height_mm - in),
                        Vec2(bp.width_mm - in, bp.height_mm - in)}) {
    canvas.path(Layer::Print, {v - Vec2(2.5, 0), v + Vec2(2.5, 0)}, false, s);
    canvas.path(Layer::Print, {v - Vec2(0, 2.5), v + Vec2(0, 2.5)}, false, s);
  }
}

// The scale bar, the legend and the sheet number, in the band above the bottom margin.
void draw_footer(Canvas& canvas, const Blueprint& bp, int sheet, const std::string& title) {
  const double y = bp.height_mm - bp.margin_mm - 0.5 * bp.footer_mm;
  double x = bp.margin_mm;
  Style bar;
  bar.width = 0.3;
  canvas.path(Layer::Print, {{x, y}, {x + 50, y}}, false, bar);
  for (int k = 0; k <= 5; ++k)
    canvas.path(Layer::Print, {{x + 10 * k, y - (k % 5 ? 1.2 : 2.0)}, {x + 10 * k, y + (k % 5 ? 1.2 : 2.0)}}, false, bar);
  canvas.text({x + 25, y + 4.5}, "50 mm: check it measures so", 2.4, 0.5, false, kBlack);
  x += 58;
  auto sample = [&](Style s, const std::string& name, bool box) {
    if (box) {
      s.filled = true;
      canvas.path(Layer::Print, {{x, y - 1.5}, {x + 7, y - 1.5}, {x + 7, y + 1.5}, {x, y + 1.5}}, true, s);
    } else {
      canvas.path(Layer::Print, {{x, y}, {x + 9, y}}, false, s);
    }
    canvas.text({x + 10.5, y + 1.0}, name, 2.6, 0.0, false, kBlack);
    x += 16 + 1.5 * static_cast<double>(name.size());
  };
  Style cut;
  cut.width = 0.3;
  sample(cut, "cut", false);
  Style mountain;
  mountain.width = 0.3, mountain.stroke = kMountain, mountain.dash = std::vector<double>{3.0, 1.0, 0.6, 1.0};
  sample(mountain, "mountain fold", false);
  Style valley;
  valley.width = 0.3, valley.stroke = kValley, valley.dash = std::vector<double>{2.0, 1.2};
  sample(valley, "valley fold", false);
  Style glue;
  glue.fill = kGlue, glue.width = 0.2, glue.stroke = kGrey;
  sample(glue, "glue here", true);
  canvas.text({bp.width_mm - bp.margin_mm, y + 1.0}, "sheet " + std::to_string(sheet) + "/" + std::to_string(bp.page_count()),
              2.6, 1.0, true, kBlack);
  canvas.text({bp.width_mm - bp.margin_mm, y + 4.5}, title, 2.4, 1.0, false, kGrey);
}

// The book page with the ground piece in place, scaled into a box, over
// the pieces that go onto the page with it.
void draw_diagram(Canvas& canvas, const Blueprint& bp, const Vec2& corner, double size) {
  const double scale = size / std::max(bp.book_width_mm, bp.book_height_mm);
  const Vec2 centre = corner + 0.5 * scale * Vec2(bp.book_width_mm, bp.book_height_mm);
  auto to_sheet = [&](const Vec2& p) { return Vec2(centre.x() + scale * p.x(), centre.y() - scale * p.y()); };
  auto on_sheet = [&](const Polygon2& outline) {
    Polygon2 sheet;
    for (const Vec2& v : outline) sheet.push_back(to_sheet(v));
    return sheet;
  };
  const double w = 0.5 * bp.book_width_mm, h = 0.5 * bp.book_height_mm;
  Style page;
  page.width = 0.3;
  canvas.path(Layer::Print, {to_sheet({-w, -h}), to_sheet({w, -h}), to_sheet({w, h}), to_sheet({-w, h})}, true, page);
  const Polygon2 g = on_sheet(bp.ground_on_page);
  const Vec2 ground_label = centre_of(g) + Vec2(0, 1.2);
  std::vector<Polygon2> outlines{g};
  std::vector<Eigen::AlignedBox2d> taken{{ground_label - Vec2(1.5, 3.5), ground_label + Vec2(1.5, 0.5)}};
  Style beside;
  beside.filled = true, beside.fill = kTabFill, beside.width = 0.2, beside.stroke = kBlack;
  for (const Blueprint::PieceOnPage& piece : bp.with_ground_on_page) {
    outlines.push_back(on_sheet(piece.outline));
    canvas.path(Layer::Print, outlines.back(), true, beside);
  }
  Style ground;
  ground.filled = true, ground.fill = kGlue, ground.width = 0.25, ground.stroke = kBlack;
  canvas.path(Layer::Print, g, true, ground);
  canvas.text(ground_label, "1", 3.5, 0.5, true, kBlack);
  // Each number where its piece shows past the ground and the others.
  for (size_t i = 0; i < bp.with_ground_on_page.size(); ++i) {
    const std::string part = std::to_string(bp.with_ground_on_page[i].part);
    const double text_size = std::max(2.6, bp.min_text_mm);
    const Vec2 half(0.3 * text_size * static_cast<double>(part.size()), 0.5 * text_size);
    std::vector<Polygon2> others = outlines;
    others.erase(others.begin() + static_cast<long>(i) + 1);
    const Vec2 spot = label_spot(outlines[i + 1], half, others, taken);
    taken.emplace_back(spot - half, spot + half);
    canvas.text(spot + Vec2(0, 0.35 * text_size), part, text_size, 0.5, false, kBlack);
  }
  Style cross;
  cross.width = 0.2, cross.stroke = kGrey, cross.dash = std::vector<double>{1.0, 1.0};
  canvas.path(Layer::Print, {to_sheet({-w, 0}), to_sheet({w, 0})}, false, cross);
  canvas.path(Layer::Print, {to_sheet({0, -h}), to_sheet({0, h})}, false, cross);
  auto whole = [](double v) { return std::to_string(static_cast<long>(std::lround(v))); };
  canvas.text(to_sheet({0, -h}) + Vec2(0, 4),
              "book page, " + whole(bp.book_width_mm) + " x " + whole(bp.book_height_mm) +
                  " mm (the dashed lines cross at its centre)",
              2.6, 0.5, false, kGrey);
  if (!bp.with_ground_on_page.empty())
    canvas.text(to_sheet({0, -h}) + Vec2(0, 7.5), "pale: the pieces that go onto the page with piece 1", 2.6, 0.5,
                false, kGrey);
}

void draw_sheets(Canvas& canvas, const Blueprint& bp, const std::string& title, bool assembly) {
  Textures textures(bp.dpi);
  int sheet = 0;
  for (const BlueprintPage& page : bp.pages) {
    if (sheet) canvas.next_page();
    ++sheet;
    for (const Piece& piece : page.pieces) draw_piece(canvas, piece, textures, bp.min_text_mm);
    draw_footer(canvas, bp, sheet, title);
    if (!bp.duplex) continue;
    draw_duplex_crosses(canvas, bp);
    if (!assembly) continue;  // the SVG is for cutting: fronts only
    canvas.next_page();
    ++sheet;
    for (const Piece& piece : page.pieces) draw_piece_back(canvas, piece, textures, bp.width_mm, bp.min_text_mm);
    draw_duplex_crosses(canvas, bp);
    draw_footer(canvas, bp, sheet, title + " (back of sheet " + std::to_string(sheet - 1) + ")");
  }
  if (!assembly) return;
  for (size_t k = 0; k < bp.assembly_pages.size(); ++k) {
    canvas.next_page();
    ++sheet;
    double y = bp.margin_mm + 6.0;
    canvas.text({bp.margin_mm, y}, "Assembly: " + title + (k ? " (continued)" : ""), 5.0, 0.0, true, kBlack);
    y = bp.margin_mm + bp.assembly_title_mm;
    if (k == 0 && bp.assembly_diagram_mm > 0) {
      draw_diagram(canvas, bp, {bp.margin_mm + 0.5 * (bp.width_mm - 2 * bp.margin_mm - bp.assembly_diagram_mm + 10), y},
                   bp.assembly_diagram_mm - 10);
      y += bp.assembly_diagram_mm;
    }
    for (const std::string& line : bp.assembly_pages[k]) {
      y += bp.assembly_line_mm;
      canvas.text({bp.margin_mm, y - 1.2}, line, 3.1, 0.0, false, kBlack);
    }
    draw_footer(canvas, bp, sheet, title);
  }
}

}  // namespace

void write_blueprint_pdf(const Blueprint& bp, const std::string& path, const std::string& title) {
  PdfCanvas canvas(path, bp.width_mm, bp.height_mm);
  draw_sheets(canvas, bp, title, true);
  canvas.finish();
}

void write_blueprint_svg(const Blueprint& bp, const std::string& path, const std::string& title) {
  SvgCanvas canvas;
  draw_sheets(canvas, bp, title, false);
  canvas.write(path, bp.width_mm, bp.height_mm, static_cast<int>(bp.pages.size()), title);
}

Blueprint make_blueprint(const std::string& design_path, const std::string& pdf_path, const std::string& svg_path,
                         BlueprintOptions options) {
  check_output_path(pdf_path, "PDF");
  if (!svg_path.empty()) check_output_path(svg_path, "SVG");
  const Design design = read_design(design_path);
  options.texture_directory = std::filesystem::absolute(design_path).parent_path().string();
  const Blueprint bp = layout_blueprint(design, options);
  const std::string title = std::filesystem::path(design_path).stem().string();
  write_blueprint_pdf(bp, pdf_path, title);
  if (!svg_path.empty()) write_blueprint_svg(bp, svg_path, title);
  return bp;
}

}  // namespace popup
