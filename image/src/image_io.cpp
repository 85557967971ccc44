#include "vagus/image_io.h"

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include <png.h>
#include <turbojpeg.h>

namespace vagus {
namespace {

void set_error(std::string* error, std::string text) {
  if (error) *error = std::move(text);
}

struct PngWriteState {
  std::vector<std::uint8_t>* out;
};

void png_write_to_vector(png_structp png, png_bytep data, png_size_t length) {
  auto* state = static_cast<PngWriteState*>(png_get_io_ptr(png));
  state->out->insert(state->out->end(), data, data + length);
}
void png_flush_nothing(png_structp) {}

// libpng reports errors by longjmp; keep everything with destructors outside these frames.
bool png_encode_raw(const std::uint8_t* rgba, int width, int height, int compression,
                    std::vector<std::uint8_t>& out, std::string& message) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) {
    message = "libpng: cannot create write struct";
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    message = "libpng: cannot create info struct";
    return false;
  }
  PngWriteState state{&out};
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y)
    rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(
        rgba + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 4);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    message = "libpng: encoding failed";
    return false;
  }
  png_set_write_fn(png, &state, png_write_to_vector, png_flush_nothing);
  png_set_compression_level(png, std::clamp(compression, 0, 9));
  png_set_IHDR(png, info, static_cast<png_uint_32>(width),
               static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool write_bytes(const std::filesystem::path& file, const std::vector<std::uint8_t>& bytes,
                 std::string* error) {
  // Write beside the target and rename, so a reader never sees half a file.
  std::filesystem::path tmp = file;
  tmp += ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      set_error(error, "cannot open " + tmp.string() + " for writing");
      return false;
    }
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      set_error(error, "cannot write " + tmp.string());
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    set_error(error, "cannot rename to " + file.string() + ": " + ec.message());
    std::filesystem::remove(tmp, ec);
    return false;
  }
  return true;
}

struct PngReadResult {
  int width = 0, height = 0;
  bool ok = false;
};

PngReadResult png_decode_raw(FILE* fp, std::vector<std::uint8_t>& rgba, std::string& message) {
  PngReadResult result;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) {
    message = "libpng: cannot create read struct";
    return result;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    message = "libpng: cannot create info struct";
    return result;
  }
  // No local object with a destructor is changed between setjmp and the end of the reads,
  // so a libpng error (longjmp) leaves nothing indeterminate behind: rows go straight into
  // `rgba`, one at a time.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    message = "libpng: not a readable PNG";
    result.ok = false;
    return result;
  }
  png_init_io(png, fp);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w == 0 || h == 0 || w > static_cast<png_uint_32>(kMaxFrameWidth) ||
      h > static_cast<png_uint_32>(kMaxFrameHeight)) {
    png_destroy_read_struct(&png, &info, nullptr);
    message = "PNG size outside 1x1 .. " + std::to_string(kMaxFrameWidth) + "x" +
              std::to_string(kMaxFrameHeight);
    return result;
  }
  const int colour = png_get_color_type(png, info);
  if (png_get_bit_depth(png, info) == 16) png_set_strip_16(png);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8)
    png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (colour == PNG_COLOR_TYPE_GRAY || colour == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(png);
  if (!(colour & PNG_COLOR_MASK_ALPHA)) png_set_filler(png, 0xff, PNG_FILLER_AFTER);
  const int passes = png_set_interlace_handling(png);  // Adam7: every row, once per pass
  png_read_update_info(png, info);
  rgba.assign(static_cast<std::size_t>(w) * h * 4, 0);
  for (int pass = 0; pass < passes; ++pass)
    for (png_uint_32 y = 0; y < h; ++y)
      png_read_row(png, rgba.data() + static_cast<std::size_t>(y) * w * 4, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  result.width = static_cast<int>(w);
  result.height = static_cast<int>(h);
  result.ok = true;
  return result;
}

}  // namespace

bool valid_rgba(std::span<const std::uint8_t> rgba, int width, int height, std::string* error) {
  if (width < 1 || height < 1 || width > kMaxFrameWidth || height > kMaxFrameHeight) {
    set_error(error, "frame size " + std::to_string(width) + "x" + std::to_string(height) +
                         " outside 1x1 .. " + std::to_string(kMaxFrameWidth) + "x" +
                         std::to_string(kMaxFrameHeight));
    return false;
  }
  if (rgba.size() != static_cast<std::size_t>(width) * height * 4) {
    set_error(error, "frame buffer holds " + std::to_string(rgba.size()) +
                         " bytes, width * height * 4 is " +
                         std::to_string(static_cast<std::size_t>(width) * height * 4));
    return false;
  }
  return true;
}

bool valid_image(const Image& frame, std::string* error) {
  return valid_rgba(frame.rgba, frame.width, frame.height, error);
}

std::vector<std::uint8_t> encode_png(std::span<const std::uint8_t> rgba, int width, int height,
                                     std::string* error, int compression) {
  std::vector<std::uint8_t> out;
  if (!valid_rgba(rgba, width, height, error)) return out;
  std::string message;
  if (!png_encode_raw(rgba.data(), width, height, compression, out, message)) {
    set_error(error, message);
    out.clear();
  }
  return out;
}

std::vector<std::uint8_t> encode_png(const Image& frame, std::string* error, int compression) {
  return encode_png(frame.rgba, frame.width, frame.height, error, compression);
}

bool write_png(const std::filesystem::path& file, const Image& frame, std::string* error,
               int compression) {
  std::string message;
  auto bytes = encode_png(frame, &message, compression);
  if (bytes.empty()) {
    set_error(error, message);
    return false;
  }
  return write_bytes(file, bytes, error);
}

std::optional<Image> read_png(const std::filesystem::path& file, std::string* error) {
  FILE* fp = std::fopen(file.c_str(), "rb");
  if (!fp) {
    set_error(error, "cannot open " + file.string());
    return std::nullopt;
  }
  unsigned char signature[8] = {};
  if (std::fread(signature, 1, 8, fp) != 8 || png_sig_cmp(signature, 0, 8) != 0) {
    std::fclose(fp);
    set_error(error, file.string() + " is not a PNG file");
    return std::nullopt;
  }
  std::rewind(fp);
  Image frame;
  std::string message;
  const PngReadResult r = png_decode_raw(fp, frame.rgba, message);
  std::fclose(fp);
  if (!r.ok) {
    set_error(error, file.string() + ": " + message);
    return std::nullopt;
  }
  frame.width = r.width;
  frame.height = r.height;
  return frame;
}

std::vector<std::uint8_t> encode_jpeg(std::span<const std::uint8_t> rgba, int width, int height,
                                      int quality, std::string* error) {
  std::vector<std::uint8_t> out;
  if (!valid_rgba(rgba, width, height, error)) return out;
  tjhandle handle = tjInitCompress();
  if (!handle) {
    set_error(error, "turbojpeg: cannot initialise the compressor");
    return out;
  }
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(handle, rgba.data(), width, width * 4, height, TJPF_RGBA, &buffer,
                             &size, TJSAMP_420, std::clamp(quality, 1, 100), TJFLAG_FASTDCT);
  if (rc != 0) {
    set_error(error, std::string("turbojpeg: ") + tjGetErrorStr2(handle));
  } else {
    out.assign(buffer, buffer + size);
  }
  tjFree(buffer);
  tjDestroy(handle);
  return out;
}

std::vector<std::uint8_t> encode_jpeg(const Image& frame, int quality, std::string* error) {
  return encode_jpeg(frame.rgba, frame.width, frame.height, quality, error);
}

bool write_jpeg(const std::filesystem::path& file, const Image& frame, int quality,
                std::string* error) {
  std::string message;
  auto bytes = encode_jpeg(frame, quality, &message);
  if (bytes.empty()) {
    set_error(error, message);
    return false;
  }
  return write_bytes(file, bytes, error);
}

std::optional<Image> decode_jpeg(const std::vector<std::uint8_t>& data, std::string* error) {
  tjhandle handle = tjInitDecompress();
  if (!handle) {
    set_error(error, "turbojpeg: cannot initialise the decompressor");
    return std::nullopt;
  }
  int w = 0, h = 0, sub = 0, space = 0;
  if (data.empty() || tjDecompressHeader3(handle, data.data(), data.size(), &w, &h, &sub, &space) != 0 ||
      w < 1 || h < 1 || w > kMaxFrameWidth || h > kMaxFrameHeight) {
    set_error(error, "not a JPEG within the size limits");
    tjDestroy(handle);
    return std::nullopt;
  }
  Image frame;
  frame.width = w;
  frame.height = h;
  frame.rgba.resize(static_cast<std::size_t>(w) * h * 4);
  if (tjDecompress2(handle, data.data(), data.size(), frame.rgba.data(), w, w * 4, h, TJPF_RGBA,
                    0) != 0) {
    set_error(error, std::string("turbojpeg: ") + tjGetErrorStr2(handle));
    tjDestroy(handle);
    return std::nullopt;
  }
  tjDestroy(handle);
  return frame;
}

}  // namespace vagus
