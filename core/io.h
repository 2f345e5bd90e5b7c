/* io.h: reading and writing maps, pyramid levels, hit files and exports.
 *
 * Formats (docs/FORMATS.md):
 *   EXR   through OpenEXRCore: read scanline or tiled, half or float, any
 *         data window, level 0 of a mipmapped file, every full-resolution
 *         channel (subsampled and uint channels are skipped and named);
 *         write scanline, ZIP, float32 or half. The native document is an
 *         RGBA float32 EXR with the canonical channels as they are.
 *   PNG   read through stb_image (8 or 16 bits), written through libpng.
 *   TGA   read through stb_image (every variant it reads, RLE included),
 *         written through stb_image_write (8 bits).
 *   BMP, JPEG  read through stb_image.
 *   TIFF  read through libtiff: 1 to 4 samples of 8, 16 or 32-bit integers
 *         or 32/64-bit floats, strips or tiles, either planar layout.
 *   RAW16 (.r16, .raw) little-endian unsigned 16-bit, one channel, top row
 *         first; read and written here.
 * Every write is atomic (afile.h), and every writer reads its file back
 * and compares it with what it meant to store before the file replaces the
 * target. Every reader checks the claimed size against ST_MAX_DIM before it
 * allocates anything.
 *
 * Images (image.h) are caller-owned st_image values freed with
 * st_image_free. Not thread-safe (the error detail is shared).
 */
#ifndef ST_IO_H
#define ST_IO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "map.h"

#include "image.h"

typedef enum st_exr_type { ST_EXR_FLOAT = 0, ST_EXR_HALF = 1 } st_exr_type;

/* Reads every full-resolution half or float channel of the first part of an
 * EXR file (scanline or tiled, level 0), converted to float, channels in the
 * file's (alphabetical) order; subsampled and uint channels are skipped and
 * named in the note, as are further mipmap levels.
 * Errors: ST_ERR_NOFILE, ST_ERR_FORMAT (garbage, truncated, deep, or no
 * channel it can read), ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_exr_read(const char *path, st_image *out);

/* As st_exr_read, but a file whose channels are exactly R, G, B and A gives
 * them in that order (the map's layer order) rather than the file's. */
int st_exr_read_layers(const char *path, st_image *out);

/* st_exr_read_layers for a map: a file of R, G, B, A whose strataChannels
 * says its texels need 1 or 2 channels is read into those (out->nch), the
 * others checked to be +0 (out->pad of them); a file that says wrong is read
 * whole. */
int st_exr_read_map(const char *path, st_image *out);

/* The strataOrigin attribute of an EXR file (st_map_save_recovery) into
 * `out`, or "" where it has none (or one longer than n - 1 bytes). Reads the
 * header only. */
int st_exr_read_origin(const char *path, char *out, size_t n);

/* EXR reads and writes of images of a megatexel or more decode (encode)
 * their chunks on n threads, at most 8 (0, the default: the processors
 * online; 1: the calling thread only). A threaded write is the same bytes. */
void st_exr_set_threads(int n);
/* The threads the last EXR write encoded on (for tests). */
int st_exr_write_threads(void);

/* Reads one channel: the exact name, else the one name that matches it
 * ignoring case. Errors as st_exr_read; ST_ERR_FORMAT names the channels
 * the file has when none matches, or why the one asked for cannot be read. */
int st_exr_read_channel(const char *path, const char *name, st_image *out);

/* Writes an interleaved image as a scanline EXR. `depth` > 0 and
 * `tile_size` > 0 are stored as the strataDepth and strataTileSize
 * attributes. Half values are rounded to nearest, ties to even
 * (st_half_from_float). A chunk that compression does not shrink is stored
 * raw. Before the file replaces the target it is read back and compared
 * with the image, bit for bit (st_exr_verify).
 * Errors: ST_ERR_IO (the detail says why; the target is unchanged),
 * ST_ERR_NOMEM. */
int st_exr_write(const char *path, const st_image *img, st_exr_type type);

/* The compressions strata writes (st_exr_write uses the native one); any
 * OpenEXR reader opens each. bench scale measures them. */
typedef enum st_exr_compression {
    ST_EXR_ZIP,
    ST_EXR_ZIPS,
    ST_EXR_PIZ,
    ST_EXR_RLE,
    ST_EXR_NONE,
    ST_EXR_COMPRESSIONS
} st_exr_compression;
#define ST_EXR_NATIVE_COMPRESSION ST_EXR_ZIP
int st_exr_write_with(const char *path, const st_image *img, st_exr_type type,
                      st_exr_compression compression);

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

/* Reads a PNG, TGA, BMP or JPEG image (1 to 4 channels, 8 or 16 bits)
 * scaled to [0,1]. Errors: ST_ERR_NOFILE, ST_ERR_FORMAT, ST_ERR_LIMIT,
 * ST_ERR_NOMEM. */
int st_stb_read(const char *path, st_image *out);

/* Reads the first image of a TIFF file: 1 to 4 samples (grey, grey + alpha,
 * RGB, RGBA) of unsigned 8/16/32-bit integers (scaled to [0,1]), signed
 * integers or floats (as they are). GeoTIFF tags are named in the note and
 * kept in out->geo, not interpreted; GDAL_NODATA becomes the no-data value.
 * Errors: ST_ERR_NOFILE, ST_ERR_FORMAT (the detail names the layout found),
 * ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_tiff_read(const char *path, st_image *out);

/* Writes a TIFF of 1 to 4 channels (grey, grey + alpha, RGB, RGBA):
 * `bits` 16 stores values in [0,1] as 16-bit codes (clamped, rounded to
 * nearest), 32 stores them as float32 as they are; deflate-compressed,
 * BigTIFF past 3.5 GB of samples. img->geo, when set, is written as the
 * GeoTIFF tags it names. Atomic and read back. Errors: ST_ERR_ARG (another
 * layout, or img->geo not well formed), ST_ERR_IO, ST_ERR_NOMEM. */
int st_tiff_write(const char *path, const st_image *img, int bits);

/* Whether `geo` is the text form of GeoTIFF tags that st_tiff_read makes:
 * lines "Name=values\n" naming ModelTiepoint, ModelPixelScale,
 * ModelTransformation, GeoKeyDirectory, GeoDoubleParams (comma-separated
 * numbers; shorts for GeoKeyDirectory) or GeoAsciiParams (the characters,
 * "\xHH" for a backslash and bytes outside 32..126), each at most once. */
bool st_geo_valid(const char *geo);

/* Makes the GeoTIFF and GDAL tags known to libtiff (for writers in tests);
 * st_tiff_read calls it. */
void st_tiff_register_tags(void);

/* Reads RAW16: w x h little-endian unsigned 16-bit samples, top row first,
 * scaled to [0,1]. w = h = 0 takes a square size from the file length.
 * Errors: ST_ERR_NOFILE, ST_ERR_FORMAT (a length that fits no square, or
 * not the size given), ST_ERR_LIMIT, ST_ERR_NOMEM. */
int st_raw16_read(const char *path, int w, int h, st_image *out);

/* Writes a one-channel image of values in [0,1] (clamped, rounded to
 * nearest) as RAW16. Errors: ST_ERR_ARG (more channels), ST_ERR_IO,
 * ST_ERR_NOMEM. */
int st_raw16_write(const char *path, const st_image *img);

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
/* The same as an RGBA PNG, alpha kept: `render`'s images (255 on relief,
 * 128 on the floor, 0 elsewhere). */
int st_png_write_rgba8(const char *path, int w, int h, const unsigned char *rgba, bool bottom_up);

/* ---- maps ---- */

typedef struct st_load_opts {
    bool depth_convention; /* the file stores depth = 1 - height (Policarpo) */
    const char *channel;   /* read this one channel as a single height field;
                            * NULL detects (st_map_load) */
    bool normalize;        /* map the file's [min,max] onto [0,1] */
    int raw_size[2];       /* RAW16 width and height; 0 takes a square */
} st_load_opts;

typedef struct st_load_info {
    size_t canonicalized; /* texels the import had to change */
    bool single_channel;  /* the file held one height field */
    bool native;          /* an RGBA EXR read as it is: a document, not an import */
    const char *format;   /* "exr", "png", "tga", "bmp", "jpeg", "tiff" or "raw16" */
    size_t nodata;        /* texels holding the no-data value, read as floor */
    char how[512];        /* one line: how the file was read (empty for a
                           * native document that needed no change) */
} st_load_info;

/* Loads a map. The reader is chosen by the file name extension (exr, png,
 * tga, bmp, jpg/jpeg, tif/tiff, r16/raw), else by the file's first bytes.
 * With opts->channel, that one channel is a single height field (R, G, B,
 * A or Y for images, where a grey image's R, G and B are its grey and a
 * colour image's Y its Rec. 709 luminance; any channel name for EXR).
 * Without it: R,G,B,A with R = G = B everywhere is one height field (the
 * grey), other R,G,B,A the four layers; one channel, or grey + alpha, is one
 * height field; colour RGB is its luminance; RGB holding unit normals and
 * no height is ST_ERR_FORMAT; an EXR with Y among other channels reads Y.
 * Heights outside [0,1] are ST_ERR_VALUE naming the range found, unless
 * opts->normalize maps [min,max] onto [0,1] (the map keeps the range in
 * m->units). NaN or infinite heights are ST_ERR_VALUE; non-canonical texels
 * are canonicalized and counted. `opts` and `info` may be NULL. */
int st_map_load(const char *path, const st_load_opts *opts, st_map **out, st_load_info *info);

/* Saves the native document: RGBA float32 scanline EXR with the map's depth,
 * tile size and source units as attributes. Atomic. */
int st_map_save(const char *path, const st_map *m);
/* The same in another compression: the editor's recovery file is written
 * with RLE, which wrote an 8192 x 8192 map about 4 times as fast as ZIP on one thread
 * (docs/BENCHMARKS.md) for a file a quarter bigger. */
int st_map_save_with(const char *path, const st_map *m, st_exr_compression compression);
/* The editor's recovery file: st_map_save_with in RLE, with `origin` (where
 * the work is saved; NULL or "" for none) in the attribute strataOrigin. */
int st_map_save_recovery(const char *path, const st_map *m, const char *origin);

/* The map as an RGBA EXR whatever channels it stores (those it does not are
 * written as their zeros, without a copy of the map), with the document's
 * attributes when `native`. Atomic and read back. */
int st_map_write_rgba(const char *path, const st_map *m, st_exr_type type,
                      st_exr_compression compression, bool native);

/* Writes `n` floats per texel of a w x h buffer as one image file chosen by
 * extension: .exr (float32, or half when `half`), .tif/.tiff (float32),
 * .png (16-bit), .tga (8-bit) or .r16/.raw (RAW16, n = 1 only). `names`
 * gives the EXR channel names. `encode_signed` maps values from [-1,1] to
 * [0,1] for the integer formats (normal maps). */
int st_write_by_extension(const char *path, int w, int h, int n, const float *px,
                          const char *const *names, bool half, bool encode_signed);

/* How st_write_image writes. */
typedef struct st_write_opts {
    bool half;          /* an EXR in half floats */
    int tiff_bits;      /* a TIFF in 16-bit codes (16) or float32 (32, or 0) */
    bool encode_signed; /* -1..1 as 0..1 in the formats of codes (16-bit TIFF too) */
    const char *geo;    /* GeoTIFF tags for a TIFF (st_geo_valid's form), or NULL */
} st_write_opts;
/* st_write_by_extension with the TIFF's samples and tags. */
int st_write_image(const char *path, int w, int h, int n, const float *px, const char *const *names,
                   const st_write_opts *o);

struct st_pyramid;

/* Writes DIR/level_00.exr .. one RGBA float32 EXR per level of p, a
 * pyramid of m, creating DIR when it does not exist. The smooth model's
 * level 0 is `bounds` where given (the footprint bounds read back from a
 * GPU, in the level's channels), else computed from the map for the write.
 * Errors: ST_ERR_IO, ST_ERR_NOMEM. */
int st_pyramid_save_dir(const struct st_pyramid *p, const st_map *m, const float *bounds,
                        const char *dir);

/* Writes a text file atomically, read back and compared before it replaces
 * the target. Errors: ST_ERR_IO, ST_ERR_NOMEM. */
int st_text_write(const char *path, const char *text);
/* The same for n bytes of any kind. */
int st_bytes_write(const char *path, const void *buf, size_t n);

/* Lower-case extension of `path` without the dot, or "" when none. */
const char *st_path_ext(const char *path, char buf[8]);

#endif
