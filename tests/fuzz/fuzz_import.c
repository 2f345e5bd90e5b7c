/* Fuzz target: the imports beyond PNG and TGA (BMP and JPEG through stb,
 * TIFF through libtiff, RAW16) and the import's choices (--channel,
 * --normalize, --depth-map). The first byte picks the format and the
 * options. Inputs that claim more than 128 x 128 texels are skipped, as in
 * fuzz_image: decoding them is correct but slow. */
#include <stdint.h>
#include <stdio.h>
#include <tiffio.h>

#include "stb_image.h"

#include "fuzz_util.h"
#include "io.h"

static void quiet(const char *module, const char *fmt, va_list ap)
{
    (void)module;
    (void)fmt;
    (void)ap;
}

/* The size a TIFF claims, without reading its pixels. */
static bool tiff_small(const char *path)
{
    TIFFSetErrorHandler(quiet);
    TIFFSetWarningHandler(NULL);
    TIFF *t = TIFFOpen(path, "r");
    if (!t)
        return true; /* the import refuses it: cheap */
    uint32_t w = 0, h = 0;
    TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(t, TIFFTAG_IMAGELENGTH, &h);
    TIFFClose(t);
    return (uint64_t)w * h <= 128 * 128;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 20))
        return 0;
    static const char *const exts[4] = {".bmp", ".jpg", ".tif", ".r16"};
    static const char *const channels[4] = {NULL, "A", "Y", "G"};
    int f = data[0] & 3;
    const uint8_t *body = data + 1;
    size_t n = size - 1;
    int w, h, comp;
    if (f < 2 && stbi_info_from_memory(body, (int)n, &w, &h, &comp) && (long long)w * h > 128 * 128)
        return 0;
    if (f == 3 && n > 2 * 128 * 128)
        return 0;
    const char *path = fuzz_write_temp(body, n, exts[f]);
    if (!path || (f == 2 && !tiff_small(path)))
        return 0;
    st_load_opts opts = {.depth_convention = (data[0] & 4) != 0,
                         .normalize = (data[0] & 8) != 0,
                         .channel = channels[(data[0] >> 4) & 3]};
    if (data[0] & 64) {
        opts.raw_size[0] = 1 + (int)(n % 7);
        opts.raw_size[1] = (int)(n / 2 / (size_t)opts.raw_size[0]);
    }
    st_map *m = NULL;
    st_load_info info;
    if (st_map_load(path, &opts, &m, &info) == 0)
        st_map_destroy(&m);
    return 0;
}
