/* io.h: reading and writing maps, pyramid levels, hit files and exports.
 *
 * Formats (docs/FORMATS.md):
 *   EXR  through OpenEXRCore: read scanline or tiled, half or float, any data
 *        window; write scanline, ZIP, float32 or half. The native document is
 *        an RGBA float32 EXR with the canonical channels as they are.
 *   PNG  read through stb_image (8 or 16 bits), written through libpng.
 *   TGA  read through stb_image, written through stb_image_write (8 bits).
 * Every write is atomic (afile.h), and every writer reads its file back
 * and compares it with what it meant to store before the file replaces the
 * target. Every reader checks the claimed size against ST_MAX_DIM before it
 * allocates anything.
 *
 * Images are caller-owned st_image values freed with st_image_free. Not
 * thread-safe (the error detail is shared).
 */
#ifndef ST_IO_H
#define ST_IO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "map.h"

#define ST_IMAGE_MAX_CHANNELS 16

/* An interleaved float image. */
typedef struct st_image {
    int w, h, nch;
    float *px; /* w * h * nch */
    char names[ST_IMAGE_MAX_CHANNELS][32];
    int bits;      /* source bits per sample for PNG/TGA (8 or 16); 32/16 for EXR */
    float depth;   /* EXR attribute strataDepth, or 0 when absent */
    int tile_size; /* EXR attribute strataTileSize, or 0 when absent */
} st_image;

void st_image_free(st_image *img);

/* Names the four channels of an image R, G, B, A. */
void st_image_name_rgba(st_image *img);

/* Checks that `path` is an existing regular file before a reader opens it.
 * Errors: ST_ERR_NOFILE (missing or unreachable), ST_ERR_FORMAT (a directory
 * or device). */
int st_check_input(const char *path);

/* Allocates an image; ST_ERR_LIMIT past ST_MAX_DIM, ST_ERR_NOMEM. */
int st_image_alloc(st_image *img, int w, int h, int nch);

typedef enum st_exr_type { ST_EXR_FLOAT = 0, ST_EXR_HALF = 1 } st_exr_type;

/* Reads every channel of the first part of an EXR file (scanline or tiled,
 * level 0), converted to float, channels in the file's (alphabetical) order.
 * Errors: ST_ERR_NOFILE, ST_ERR_FORMAT (garbage, truncated, deep, subsampled
 * or uint channels), ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_exr_read(const char *path, st_image *out);

/* Writes an interleaved image as a scanline EXR. `depth` > 0 and
 * `tile_size` > 0 are stored as the strataDepth and strataTileSize
 * attributes. Half values are rounded to nearest, ties to even
 * (st_half_from_float). A chunk that compression does not shrink is stored
 * raw. Before the file replaces the target it is read back and compared
 * with the image, bit for bit (st_exr_verify).
 * Errors: ST_ERR_IO (the detail says why; the target is unchanged),
 * ST_ERR_NOMEM. */
int st_exr_write(const char *path, const st_image *img, st_exr_type type);

/* Reads `path` chunk by chunk and compares it with `img` as st_exr_write
 * would have stored it: the same size and channel names, and every value's
 * bits (float32, or the half of st_half_from_float). Never holds a second
 * copy of the image. Errors: ST_ERR_IO, whose detail names the first texel
 * and channel that differ, or why the file cannot be read. */
int st_exr_verify(const char *path, const st_image *img, st_exr_type type);

/* Chunks written so far whose compressed size equalled their raw size: the
 * library would have stored them compressed, and strata stored them raw (a
 * count for tests). */
size_t st_exr_raw_chunks(void);

/* IEEE half conversions: round to nearest, ties to even; out of range gives
 * infinity, NaN stays NaN. */
uint16_t st_half_from_float(float f);
float st_half_to_float(uint16_t h);

/* Reads a PNG or TGA image (1 to 4 channels, 8 or 16 bits) scaled to [0,1].
 * Errors: ST_ERR_NOFILE, ST_ERR_FORMAT, ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_stb_read(const char *path, st_image *out);

/* Writes a PNG of 1 to 4 channels at 8 or 16 bits from values in [0,1]
 * (clamped, rounded to nearest). Errors: ST_ERR_IO, ST_ERR_NOMEM. */
int st_png_write(const char *path, const st_image *img, int bits);

/* Writes an 8-bit TGA of 1 to 4 channels from values in [0,1] (clamped).
 * Errors: ST_ERR_IO, ST_ERR_NOMEM. */
int st_tga_write(const char *path, const st_image *img);

/* Writes 8-bit RGBA pixels (top row first, or bottom row first when
 * `bottom_up`, as GL reads them) as an RGB PNG: renders and screenshots.
 * Errors: ST_ERR_IO, ST_ERR_NOMEM. */
int st_png_write_rgb8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up);

/* ---- maps ---- */

typedef struct st_load_opts {
    bool depth_convention; /* PNG/TGA store depth = 1 - height (Policarpo) */
} st_load_opts;

typedef struct st_load_info {
    size_t canonicalized; /* texels the import had to change */
    bool single_channel;  /* the file held one height field */
    const char *format;   /* "exr", "png" or "tga" */
} st_load_info;

/* Loads a map from EXR (RGBA, or one channel Y or R read as a single height
 * field), PNG or TGA (by file name extension; 4 channels are R,G,B,A heights,
 * fewer are one height field taken from the first channel). NaN or infinite
 * heights are ST_ERR_VALUE; non-canonical texels are canonicalized and
 * counted. `opts` and `info` may be NULL. */
int st_map_load(const char *path, const st_load_opts *opts, st_map **out, st_load_info *info);

/* Saves the native document: RGBA float32 scanline EXR with the map's depth
 * and tile size as attributes. Atomic. */
int st_map_save(const char *path, const st_map *m);

/* Writes `n` floats per texel of a w x h buffer as one image file chosen by
 * extension: .exr (float32, or half when `half`), .png (16-bit) or .tga
 * (8-bit). `names` gives the EXR channel names. `encode_signed` maps values
 * from [-1,1] to [0,1] for the integer formats (normal maps). */
int st_write_by_extension(const char *path, int w, int h, int n, const float *px,
                          const char *const *names, bool half, bool encode_signed);

struct st_pyramid;

/* Writes DIR/level_00.exr .. one RGBA float32 EXR per level, creating DIR
 * when it does not exist. Errors: ST_ERR_IO. */
int st_pyramid_save_dir(const struct st_pyramid *p, const char *dir);

/* Lower-case extension of `path` without the dot, or "" when none. */
const char *st_path_ext(const char *path, char buf[8]);

#endif
