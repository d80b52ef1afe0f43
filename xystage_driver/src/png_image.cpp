// readGreyPng (specimen.h): libpng's simplified reading API, asking for the file's own sample depth so that
// grey values are passed through unchanged (no gamma conversion between 8-bit sRGB and 16-bit linear).
#include <png.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "xystage_driver/specimen.h"

namespace xystage_driver {

std::vector<float> readGreyPng(const std::string& file, int* width, int* height) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str())) {
    throw std::runtime_error("cannot read PNG '" + file + "': " + image.message);
  }
  const bool sixteen = (image.format & PNG_FORMAT_FLAG_LINEAR) != 0;
  image.format = sixteen ? PNG_FORMAT_LINEAR_Y : PNG_FORMAT_GRAY;
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  std::vector<float> grey(n);
  bool ok = false;
  if (sixteen) {
    std::vector<png_uint_16> buffer(n);
    ok = png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr) != 0;
    for (std::size_t i = 0; i < n; ++i) grey[i] = buffer[i] / 65535.0f;
  } else {
    std::vector<png_byte> buffer(n);
    ok = png_image_finish_read(&image, nullptr, buffer.data(), 0, nullptr) != 0;
    for (std::size_t i = 0; i < n; ++i) grey[i] = buffer[i] / 255.0f;
  }
  if (!ok) {
    const std::string why = image.message;
    png_image_free(&image);
    throw std::runtime_error("cannot read PNG '" + file + "': " + why);
  }
  *width = static_cast<int>(image.width);
  *height = static_cast<int>(image.height);
  return grey;
}

}  // namespace xystage_driver
