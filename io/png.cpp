#include "io/png.h"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

namespace sparseface {
namespace {

// libpng reports errors by calling an error function that must not return;
// ours keeps the message and longjmps back to encode(). Nothing with a
// destructor lives in encode() or the libpng frames it skips, so the jump
// is well defined in C++.
struct PngErrorState {
  char message[256] = "unknown libpng error";
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof state->message, "%s", message);
  std::longjmp(png_jmpbuf(png), 1);
}

void on_png_warning(png_structp, png_const_charp) {}  // warnings change nothing we write

struct PngImage {
  std::uint32_t width;
  std::uint32_t height;
  int bit_depth;
  int color_type;
  png_bytepp rows;  // height pointers into bytes in PNG order
};

// Returns false on a libpng error (message in `errors`).
bool encode(std::FILE* file, const PngImage& image, PngErrorState& errors) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(errors.message, sizeof errors.message, "cannot create the libpng writer");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    std::snprintf(errors.message, sizeof errors.message, "cannot create the libpng info");
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, image.width, image.height, image.bit_depth, image.color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, image.rows);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

Status check_size(const std::filesystem::path& path, int width, int height, std::size_t values, std::size_t per_pixel) {
  if (width <= 0 || height <= 0) {
    return Error{ErrorCode::kInvalidArgument,
                 path.string() + ": image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty"};
  }
  const std::size_t expected = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * per_pixel;
  if (values != expected) {
    return Error{ErrorCode::kInvalidArgument, path.string() + ": " + std::to_string(values) + " values for a " +
                                                  std::to_string(width) + "x" + std::to_string(height) +
                                                  " image, which needs " + std::to_string(expected)};
  }
  return ok_status();
}

// `bytes` holds the pixels already in PNG's byte order (16-bit big-endian).
Status write_png(const std::filesystem::path& path, int width, int height, int bit_depth, int color_type,
                 std::vector<std::uint8_t>& bytes) {
  const std::size_t row_bytes = bytes.size() / static_cast<std::size_t>(height);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (std::size_t r = 0; r < rows.size(); ++r) rows[r] = bytes.data() + r * row_bytes;

  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    return Error{ErrorCode::kIo, path.string() + ": cannot open for writing: " + std::strerror(errno)};
  }
  PngErrorState errors;
  const PngImage image{static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), bit_depth, color_type,
                       rows.data()};
  const bool encoded = encode(file, image, errors);
  const bool closed = std::fclose(file) == 0;
  if (!encoded || !closed) {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);  // no half-written image left behind
    return Error{ErrorCode::kIo, path.string() + ": writing PNG failed: " +
                                     (encoded ? std::string(std::strerror(errno)) : std::string(errors.message))};
  }
  return ok_status();
}

}  // namespace

Status write_png_gray8(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> pixels) {
  if (Status s = check_size(path, width, height, pixels.size(), 1); !s) return s;
  std::vector<std::uint8_t> bytes(pixels.begin(), pixels.end());
  return write_png(path, width, height, 8, PNG_COLOR_TYPE_GRAY, bytes);
}

Status write_png_gray16(const std::filesystem::path& path, int width, int height,
                        std::span<const std::uint16_t> pixels) {
  if (Status s = check_size(path, width, height, pixels.size(), 1); !s) return s;
  std::vector<std::uint8_t> bytes(pixels.size() * 2);
  for (std::size_t i = 0; i < pixels.size(); ++i) {  // PNG stores 16-bit samples big-endian
    bytes[2 * i] = static_cast<std::uint8_t>(pixels[i] >> 8);
    bytes[2 * i + 1] = static_cast<std::uint8_t>(pixels[i] & 0xFF);
  }
  return write_png(path, width, height, 16, PNG_COLOR_TYPE_GRAY, bytes);
}

Status write_png_rgb8(const std::filesystem::path& path, int width, int height, std::span<const std::uint8_t> rgb) {
  if (Status s = check_size(path, width, height, rgb.size(), 3); !s) return s;
  std::vector<std::uint8_t> bytes(rgb.begin(), rgb.end());
  return write_png(path, width, height, 8, PNG_COLOR_TYPE_RGB, bytes);
}

}  // namespace sparseface
