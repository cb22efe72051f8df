"""Text for the frames' overlay: anti-aliased coverage masks of ASCII strings.

The text is drawn with the font that Pillow bundles (``ImageFont.load_default(size)``:
Aileron Regular, SIL Open Font Licence, Pillow >= 10.1 built with FreeType, as its wheels
are).  Pillow comes with imageio, a core dependency, so no font file is looked up on the
machine and every machine draws the same letters.  Where Pillow is older or lacks FreeType
the 5x7 bitmap font below is used instead, magnified by whole pixels to about the size
asked for.  The bundled font has no glyphs beyond ASCII: write "us", "J/m^3".

Masks are float32 arrays (rows, cols) of coverage in [0, 1], row 0 at the top, one line
high (the font's ascent + descent), so strings of one size share a baseline.
"""

from __future__ import annotations

import functools

import numpy as np

# --------------------------------------------------------------------------- bitmap font

_GLYPH_W, _GLYPH_H, _ADVANCE = 5, 9, 6  # 5x7 glyphs (+2 rows for descenders), 1 px spacing

# fmt: off
_FONT_ROWS = {
    " ": [],
    "0": [".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."],
    "1": ["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "2": [".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"],
    "3": ["#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."],
    "4": ["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."],
    "5": ["#####", "#....", "####.", "....#", "....#", "#...#", ".###."],
    "6": ["..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."],
    "7": ["#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."],
    "8": [".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."],
    "9": [".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."],
    "A": [".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"],
    "B": ["####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."],
    "C": [".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."],
    "D": ["###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."],
    "E": ["#####", "#....", "#....", "####.", "#....", "#....", "#####"],
    "F": ["#####", "#....", "#....", "####.", "#....", "#....", "#...."],
    "G": [".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"],
    "H": ["#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"],
    "I": [".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "J": ["..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."],
    "K": ["#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"],
    "L": ["#....", "#....", "#....", "#....", "#....", "#....", "#####"],
    "M": ["#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"],
    "N": ["#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"],
    "O": [".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."],
    "P": ["####.", "#...#", "#...#", "####.", "#....", "#....", "#...."],
    "Q": [".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"],
    "R": ["####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"],
    "S": [".####", "#....", "#....", ".###.", "....#", "....#", "####."],
    "T": ["#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."],
    "U": ["#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."],
    "V": ["#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."],
    "W": ["#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."],
    "X": ["#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"],
    "Y": ["#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."],
    "Z": ["#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"],
    "a": [".....", ".....", ".###.", "....#", ".####", "#...#", ".####"],
    "b": ["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."],
    "c": [".....", ".....", ".###.", "#....", "#....", "#...#", ".###."],
    "d": ["....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"],
    "e": [".....", ".....", ".###.", "#...#", "#####", "#....", ".###."],
    "f": ["..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."],
    "g": [".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."],
    "h": ["#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"],
    "i": ["..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."],
    "j": ["...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."],
    "k": ["#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."],
    "l": [".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "m": [".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#"],
    "n": [".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"],
    "o": [".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."],
    "p": [".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."],
    "q": [".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"],
    "r": [".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."],
    "s": [".....", ".....", ".####", "#....", ".###.", "....#", "####."],
    "t": [".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."],
    "u": [".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"],
    "v": [".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."],
    "w": [".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."],
    "x": [".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"],
    "y": [".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."],
    "z": [".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"],
    ".": [".....", ".....", ".....", ".....", ".....", ".##..", ".##.."],
    ",": [".....", ".....", ".....", ".....", ".....", ".##..", "..#..", ".#..."],
    ":": [".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."],
    "=": [".....", ".....", "#####", ".....", "#####", ".....", "....."],
    "-": [".....", ".....", ".....", "#####", ".....", ".....", "....."],
    "+": [".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."],
    "/": [".....", "....#", "...#.", "..#..", ".#...", "#....", "....."],
    "^": ["..#..", ".#.#.", "#...#", ".....", ".....", ".....", "....."],
    "(": ["...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."],
    ")": [".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."],
    "[": [".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."],
    "]": [".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."],
    "|": ["..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."],
    "_": [".....", ".....", ".....", ".....", ".....", ".....", ".....", "#####"],
    "%": ["##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"],
    "*": [".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."],
    "?": [".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."],
}
# fmt: on


def _glyph_bitmaps():
    out = {}
    for ch, rows in _FONT_ROWS.items():
        g = np.zeros((_GLYPH_H, _GLYPH_W), dtype=bool)
        for r, row in enumerate(rows):
            g[r] = [c == "#" for c in row]
        out[ch] = g
    return out


_GLYPHS = _glyph_bitmaps()


def text_bitmap(text: str, scale: int = 1) -> np.ndarray:
    """Boolean mask (rows, cols) of ``text`` in the 5x7 bitmap font, magnified ``scale`` times.

    Unknown characters are drawn as '?'.  Height is 9*scale; width 6*len-1 (times scale).
    """
    n = len(text)
    if n == 0:
        return np.zeros((_GLYPH_H * scale, 0), dtype=bool)
    m = np.zeros((_GLYPH_H, _ADVANCE * n - 1), dtype=bool)
    for k, ch in enumerate(text):
        m[:, k * _ADVANCE : k * _ADVANCE + _GLYPH_W] = _GLYPHS.get(ch, _GLYPHS["?"])
    if scale > 1:
        m = np.repeat(np.repeat(m, scale, axis=0), scale, axis=1)
    return m


# --------------------------------------------------------------------------- Pillow's font


@functools.lru_cache(maxsize=16)
def _freetype(size: int):
    """Pillow's bundled FreeType font at ``size`` px, or None (old Pillow, no FreeType)."""
    try:
        from PIL import ImageFont

        font = ImageFont.load_default(size=size)
    except (ImportError, TypeError, OSError, AttributeError):
        return None
    return font if hasattr(font, "getmetrics") and hasattr(font, "getlength") else None


def has_freetype(size: int = 12) -> bool:
    """Whether text is drawn with Pillow's anti-aliased font (else the bitmap font)."""
    return _freetype(int(size)) is not None


def _bitmap_scale(size: int) -> int:
    return max(1, int(round(size / 11)))  # the 9-row bitmap line is about an 11 px font's


def line_height(size: int, bitmap: bool = False) -> int:
    """Height [px] of one line of text at font size ``size`` [px]: every mask has it."""
    font = None if bitmap else _freetype(int(size))
    if font is None:
        return _GLYPH_H * _bitmap_scale(size)
    ascent, descent = font.getmetrics()
    return int(ascent + descent)


def text_width(text: str, size: int, bitmap: bool = False) -> int:
    """Width [px] of the mask of ``text`` at font size ``size`` [px]."""
    return int(text_mask(text, size, bitmap).shape[1])


@functools.lru_cache(maxsize=512)
def _mask(text: str, size: int, bitmap: bool) -> np.ndarray:
    font = None if bitmap else _freetype(size)
    if font is None:
        m = text_bitmap(text, _bitmap_scale(size)).astype(np.float32)
    else:
        from PIL import Image, ImageDraw

        w = int(np.ceil(font.getlength(text))) if text else 0
        h = line_height(size)
        if w == 0:
            m = np.zeros((h, 0), np.float32)
        else:
            im = Image.new("L", (w, h), 0)
            ImageDraw.Draw(im).text((0, 0), text, font=font, fill=255)
            m = np.asarray(im, dtype=np.float32) / 255.0
    m.setflags(write=False)
    return m


def text_mask(text: str, size: int, bitmap: bool = False) -> np.ndarray:
    """Coverage mask (rows, cols) float32 in [0, 1] of ``text`` at font size ``size`` [px]
    (read-only, cached); ``bitmap=True`` forces the bitmap font."""
    return _mask(str(text), int(size), bool(bitmap))


def paint(img: np.ndarray, mask: np.ndarray, row: int, col: int, color) -> None:
    """Blend ``color`` into ``img`` (H, W, 3) uint8 through ``mask`` (coverage in [0, 1] or bool)
    with the mask's top-left at (row, col); clipped to the image."""
    H, W = img.shape[:2]
    h, w = mask.shape
    r0, c0 = max(row, 0), max(col, 0)
    r1, c1 = min(row + h, H), min(col + w, W)
    if r0 >= r1 or c0 >= c1:
        return
    a = np.asarray(mask[r0 - row : r1 - row, c0 - col : c1 - col], dtype=np.float32)[:, :, None]
    sub = img[r0:r1, c0:c1].astype(np.float32)
    out = sub + a * (np.asarray(color, np.float32) - sub)
    img[r0:r1, c0:c1] = np.rint(out).astype(np.uint8)
