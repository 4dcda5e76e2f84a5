"""A :class:`~rotorcosim.cosim.charts.Chart` rasterized to PNG with Pillow.

The PNGs of a run are drawn here rather than by matplotlib: Pillow imports
in about 20 ms where matplotlib takes about 0.45 s, and a figure is drawn in
a few tens of milliseconds where matplotlib's artists, text layout and
constrained layout take 0.1-0.2 s even for a short run. The figures follow
matplotlib's default style (DejaVu Sans from matplotlib's own data, the
``tab10`` colours, the default sizes of text, ticks, spines, grid and legend,
5 % data margins, "nice" ticks of 1, 2, 2.5 or 5 times a power of ten, an
exponent label outside ``1e-4 <= |x| < 1e6``), so that they read like the
matplotlib figures :mod:`~rotorcosim.cosim.plots` returns for the same chart.

Drawing: each panel's data (grid, lines, vertical lines, markers) is drawn
:data:`SUPERSAMPLE` times larger and reduced by averaging, which antialiases
the lines; spines, ticks, text and the legend are drawn at the final size
(text antialiased by FreeType). Lines are read and drawn a piece at a time
(:meth:`~rotorcosim.cosim.charts.Line.pieces`) and clipped to their panel.
Not drawn as matplotlib would: value offsets (``+1e2`` on an axis whose span
is tiny against its values; its ticks are labelled in full instead), and the
placement of a legend anywhere but the upper right corner.

Example
-------
>>> import numpy as np, tempfile, pathlib
>>> from rotorcosim.cosim.charts import Chart, Panel, Line
>>> t = np.linspace(0.0, 1.0, 201)
>>> chart = Chart((6.0, 3.0), 1, 1, [Panel(
...     lines=[Line(lambda lo, hi: (t[lo:hi], np.sin(6 * t[lo:hi])), 201, "C0")],
...     xlabel="time (s)", ylabel="y")])
>>> path = save_png(chart, pathlib.Path(tempfile.mkdtemp()) / "sine.png")
>>> from PIL import Image; Image.open(path).size
(720, 360)
>>> nice_ticks(-0.013, 0.31, 9)
array([0.  , 0.05, 0.1 , 0.15, 0.2 , 0.25, 0.3 ])
>>> tick_labels(np.array([-0.5, 0.0, 0.5, 1.0]))
(['\u22120.5', '0.0', '0.5', '1.0'], None)
"""

from __future__ import annotations

import functools
import importlib.util
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .charts import Chart, Line, Panel
from .results import atomic_write

__all__ = ["save_png", "render", "layout", "Axis", "PanelLayout", "nice_ticks", "tick_labels",
           "SUPERSAMPLE"]

#: the factor the data of a panel are drawn larger by, then reduced (antialiasing)
SUPERSAMPLE = 3

#: matplotlib's default colours ("tab10" as C0..C9) and the single-letter ones used here
COLORS = {**{f"C{i}": c for i, c in enumerate(
    ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
     "#7f7f7f", "#bcbd22", "#17becf"))}, "k": "#000000", "w": "#ffffff"}

# matplotlib's default rcParams (points unless noted), so the figures read alike
FONT_SIZE = 10.0          # font.size: tick labels, axis labels
TITLE_SIZE = 12.0         # axes.titlesize and figure.titlesize "large"
LEGEND_SIZE = 8.0         # the legends' fontsize in charts
TITLE_PAD = 6.0           # axes.titlepad
LABEL_PAD = 4.0           # axes.labelpad
TICK_LENGTH = 3.5         # xtick.major.size
TICK_PAD = 3.5            # xtick.major.pad
SPINE_WIDTH = 0.8         # axes.linewidth
GRID_COLOR = "#b0b0b0"    # grid.color
MARGIN = 0.05             # axes.xmargin, axes.ymargin
FIGURE_PAD = 3.0          # constrained layout w_pad, h_pad
PANEL_GAP = 6.0           # between neighbouring panels
DASH = (3.7, 1.6)         # lines.dashed_pattern, in line widths
MARKER_EDGE = 1.0         # lines.markeredgewidth
LEGEND_FRAME = (204, 204, 204)   # legend.edgecolor "0.8"
LEGEND_ALPHA = 0.8        # legend.framealpha
# legend geometry, in units of its font size (legend.borderpad, labelspacing, ...)
LEGEND_BORDER, LEGEND_SPACING, LEGEND_HANDLE, LEGEND_TEXT_PAD, LEGEND_AXES_PAD = (
    0.4, 0.5, 2.0, 0.8, 0.5)
MINUS = "\u2212"


def save_png(chart: Chart, path: str | os.PathLike, *, dpi: int = 120) -> Path:
    """Write ``chart`` as a PNG of ``size * dpi`` pixels, atomically; return the path."""
    path = Path(path)
    image = render(chart, dpi=dpi)
    with atomic_write(path, "wb") as fh:
        image.save(fh, format="png", compress_level=6)
    return path


def render(chart: Chart, *, dpi: int = 120) -> Image.Image:
    """The RGB image of ``chart``."""
    return _Renderer(chart, dpi).draw()


def layout(chart: Chart, *, dpi: int = 120) -> list[PanelLayout]:
    """Where each panel of ``chart`` is drawn: its pixel box, view limits and ticks."""
    return _Renderer(chart, dpi).layout()


# --- ticks -------------------------------------------------------------------------------

_STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)


def nice_ticks(lo: float, hi: float, nbins: int) -> np.ndarray:
    """Ticks in ``[lo, hi]``: multiples of a step of 1, 2, 2.5 or 5 times a power of ten.

    The step is the smallest of those at least ``(hi - lo) / nbins`` that
    leaves two ticks in the range (a smaller one where none does).
    """
    span = hi - lo
    if not (span > 0 and math.isfinite(span)):
        return np.array([lo])
    raw = span / max(nbins, 1)
    scale = 10.0 ** math.floor(math.log10(raw))
    steps = [s * scale for s in _STEPS]
    first = next(i for i, s in enumerate(steps) if s >= raw * (1 - 1e-10))
    candidates = steps[first::-1] + [s * scale / 10 for s in _STEPS[-2::-1]]
    ticks = np.array([lo])
    for step in candidates:
        k0, k1 = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
        ticks = np.arange(k0, k1 + 1) * step
        if len(ticks) >= 2:
            break
    ticks[np.abs(ticks) < 1e-12 * step] = 0.0
    return ticks


def tick_labels(ticks: np.ndarray) -> tuple[list[str], int | None]:
    """Labels of ``ticks`` with the decimals they need; an exponent when large or small.

    Ticks whose largest magnitude is below 1e-4 or at least 1e6 are labelled as
    multiples of ``10**exponent`` (returned, else ``None``); negative numbers
    carry a true minus sign.
    """
    ticks = np.asarray(ticks, dtype=float)
    big = float(np.max(np.abs(ticks))) if ticks.size else 0.0
    exponent = None
    if big > 0:
        oom = math.floor(math.log10(big))
        if oom < -4 or oom >= 6:
            exponent = oom
            ticks = ticks / 10.0 ** oom
    step = float(np.min(np.diff(ticks))) if len(ticks) > 1 else max(abs(float(ticks[0])), 1.0)
    decimals = 0
    while decimals < 12 and np.any(np.abs(ticks - np.round(ticks, decimals)) > 1e-6 * step):
        decimals += 1
    labels = []
    for v in ticks:
        text = f"{v:.{decimals}f}"
        if float(text) == 0.0:
            text = text.lstrip("-")
        labels.append(text.replace("-", MINUS))
    return labels, exponent


def _exponent_text(exponent: int) -> str:
    return f"1e{exponent}".replace("-", MINUS)


# --- fonts and text ----------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _font_file() -> str | None:
    """DejaVu Sans from matplotlib's data (matplotlib's default font), without importing it."""
    spec = importlib.util.find_spec("matplotlib")
    for root in (spec.submodule_search_locations or []) if spec else []:
        path = os.path.join(root, "mpl-data", "fonts", "ttf", "DejaVuSans.ttf")
        if os.path.exists(path):
            return path
    return None


@functools.lru_cache(maxsize=None)
def _font(size_px: float) -> ImageFont.FreeTypeFont:
    path = _font_file()
    if path is None:  # Pillow's own scalable font
        return ImageFont.load_default(size_px)
    return ImageFont.truetype(path, size_px, layout_engine=ImageFont.Layout.BASIC)


@dataclass
class _Text:
    """A line of text in a font: its width and height (ascent + descent) in pixels."""

    text: str
    font: ImageFont.FreeTypeFont

    @property
    def width(self) -> float:
        return self.font.getlength(self.text) if self.text else 0.0

    @property
    def height(self) -> float:
        if not self.text:
            return 0.0
        ascent, descent = self.font.getmetrics()
        return float(ascent + descent)


# --- layout ------------------------------------------------------------------------------

@dataclass
class Axis:
    """View limits of one axis, its ticks and their labels (times ``10**exponent``)."""

    lo: float
    hi: float
    ticks: np.ndarray
    labels: list[str]
    exponent: int | None = None


@dataclass
class PanelLayout:
    """A panel's axes box ``(x0, y0, x1, y1)`` in pixels (``x1``, ``y1`` excluded) and axes."""

    box: tuple[int, int, int, int]
    x: Axis
    y: Axis


def _data_limits(panel: Panel) -> tuple[list[float], list[float]]:
    """``[xmin, xmax], [ymin, ymax]`` of the finite data of a panel (``inf`` where none)."""
    xs, ys = [math.inf, -math.inf], [math.inf, -math.inf]
    for line in panel.lines:
        lim = line.limits()
        if lim is not None:
            (a, b), (c, d) = lim
            xs = [min(xs[0], a), max(xs[1], b)]
            ys = [min(ys[0], c), max(ys[1], d)]
    for v in panel.vlines:
        xs = [min(xs[0], v.x), max(xs[1], v.x)]
    return xs, ys


def _view(lo: float, hi: float) -> tuple[float, float]:
    """Data limits widened by the margins; a single value or none made a range."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return 0.0, 1.0
    if hi - lo <= 1e-12 * max(abs(lo), abs(hi)):
        d = 0.05 * abs(lo) if lo else 0.05
        lo, hi = lo - d, hi + d
    m = MARGIN * (hi - lo)
    return lo - m, hi + m


def _equalize(x: tuple[float, float], y: tuple[float, float], w: float, h: float):
    """Widen the limits of one axis so that a data unit has the same length on both."""
    sx, sy = (x[1] - x[0]) / w, (y[1] - y[0]) / h
    if sx > sy:
        c, half = 0.5 * (y[0] + y[1]), 0.5 * sx * h
        return x, (c - half, c + half)
    c, half = 0.5 * (x[0] + x[1]), 0.5 * sy * w
    return (c - half, c + half), y


class _Renderer:
    def __init__(self, chart: Chart, dpi: int):
        self.chart, self.dpi = chart, dpi
        self.px = dpi / 72.0  # pixels per point
        self.W = int(round(chart.size[0] * dpi))
        self.H = int(round(chart.size[1] * dpi))
        self.tick_font = _font(FONT_SIZE * self.px)
        self.title_font = _font(TITLE_SIZE * self.px)
        self.legend_font = _font(LEGEND_SIZE * self.px)
        self.limits = [_data_limits(p) for p in chart.panels]
        for i, p in enumerate(chart.panels):  # a shared x axis spans the data of both
            if p.sharex is not None:
                a, b = self.limits[i][0], self.limits[p.sharex][0]
                both = [min(a[0], b[0]), max(a[1], b[1])]
                self.limits[i] = (both, self.limits[i][1])
                self.limits[p.sharex] = (both, self.limits[p.sharex][1])

    # geometry

    def _boxes(self, axes):
        """Pixel boxes ``(x0, y0, x1, y1)`` of the panels for the margins their axes need."""
        c = self.chart
        margins = [self._margins(p, ax) for p, ax in zip(c.panels, axes)]
        left = [max(margins[i][0] for i in range(k, len(margins), c.cols)) for k in range(c.cols)]
        right = [max(margins[i][1] for i in range(k, len(margins), c.cols))
                 for k in range(c.cols)]
        top = [max(m[2] for m in margins[r * c.cols:(r + 1) * c.cols]) for r in range(c.rows)]
        bottom = [max(m[3] for m in margins[r * c.cols:(r + 1) * c.cols])
                  for r in range(c.rows)]
        pad, gap = FIGURE_PAD * self.px, PANEL_GAP * self.px
        head = (_Text(c.title, self.title_font).height + pad) if c.title else 0.0
        aw = (self.W - 2 * pad - (c.cols - 1) * gap - sum(left) - sum(right)) / c.cols
        ah = (self.H - 2 * pad - head - (c.rows - 1) * gap - sum(top) - sum(bottom)) / c.rows
        aw, ah = max(aw, 10.0), max(ah, 10.0)
        boxes = []
        for i in range(len(c.panels)):
            r, k = divmod(i, c.cols)
            x0 = pad + sum(left[:k + 1]) + sum(right[:k]) + k * (aw + gap)
            y0 = pad + head + sum(top[:r + 1]) + sum(bottom[:r]) + r * (ah + gap)
            boxes.append(tuple(int(round(v)) for v in (x0, y0, x0 + aw, y0 + ah)))
        return boxes

    def _margins(self, p: Panel, ax):
        """Left, right, top and bottom room (pixels) a panel's labels need around its axes."""
        (xa, ya) = ax
        f = self.tick_font
        tick = (TICK_LENGTH + TICK_PAD) * self.px
        ylab = max((_Text(s, f).width for s in ya.labels), default=0.0)
        left = tick + ylab + ((_Text(p.ylabel, f).height + LABEL_PAD * self.px)
                              if p.ylabel else 0.0)
        xlab_w = max((_Text(s, f).width for s in xa.labels), default=0.0)
        right = 0.5 * xlab_w + (_Text(_exponent_text(xa.exponent), f).width
                                if xa.exponent is not None else 0.0)
        text_h = _Text("0", f).height
        top = (_Text(p.title, self.title_font).height + TITLE_PAD * self.px
               if p.title else 0.5 * text_h)
        if ya.exponent is not None:
            top = max(top, text_h + 2 * self.px)
        bottom = tick + text_h + ((_Text(p.xlabel, f).height + LABEL_PAD * self.px)
                                  if p.xlabel else 0.0)
        return left, right, top, bottom

    def _axes(self, boxes):
        """View limits, ticks and labels of each panel for the pixel boxes ``boxes``."""
        out = []
        for p, (xs, ys), box in zip(self.chart.panels, self.limits, boxes):
            w, h = box[2] - box[0], box[3] - box[1]
            x, y = _view(*xs), _view(*ys)
            if p.equal:
                x, y = _equalize(x, y, w, h)
            size = FONT_SIZE * self.px
            axes = []
            for (lo, hi), length, per in ((x, w, 3.0), (y, h, 2.0)):
                nbins = max(1, min(9, int(length // (per * size))))
                ticks = nice_ticks(lo, hi, nbins)
                labels, exponent = tick_labels(ticks)
                axes.append(Axis(lo, hi, ticks, labels, exponent))
            out.append(tuple(axes))
        return out

    def layout(self) -> list[PanelLayout]:
        guess = [(Axis(0, 1, np.array([0.0, 1.0]), ["0.0", "1.0"]),) * 2
                 for _ in self.chart.panels]
        boxes = self._boxes(guess)
        axes = self._axes(boxes)
        boxes = self._boxes(axes)  # the room the labels of these limits need
        axes = self._axes(boxes)
        return [PanelLayout(box, *ax) for box, ax in zip(boxes, axes)]

    # drawing

    def draw(self) -> Image.Image:
        placed = self.layout()
        boxes = [p.box for p in placed]
        axes = [(p.x, p.y) for p in placed]
        image = Image.new("RGB", (self.W, self.H), "white")
        for p, ax, box in zip(self.chart.panels, axes, boxes):
            image.paste(self._data_image(p, ax, box), box[:2])
        draw = ImageDraw.Draw(image, "RGBA")
        for p, ax, box in zip(self.chart.panels, axes, boxes):
            self._frame(draw, image, p, ax, box)
            if p.legend:
                self._legend(draw, p, box)
        if self.chart.title:
            draw.text((self.W / 2, FIGURE_PAD * self.px), self.chart.title,
                      font=self.title_font, fill="black", anchor="ma")
        return image

    def _data_image(self, p: Panel, ax, box) -> Image.Image:
        """The panel's grid and data, drawn SUPERSAMPLE times larger, then reduced."""
        s = SUPERSAMPLE
        w, h = box[2] - box[0], box[3] - box[1]
        img = Image.new("RGB", (w * s, h * s), "white")
        d = ImageDraw.Draw(img)
        xa, ya = ax
        kx, ky = w * s / (xa.hi - xa.lo), h * s / (ya.hi - ya.lo)

        def to_px(x, y):
            bound = 8.0 * max(w, h) * s  # far outside: clipped, kept finite for the rasterizer
            px = np.clip((np.asarray(x, dtype=float) - xa.lo) * kx, -bound, bound)
            py = np.clip((ya.hi - np.asarray(y, dtype=float)) * ky, -bound, bound)
            return px, py

        if p.grid is not None:  # in the middle of the pixel row or column of the tick
            gw = self._pen(p.grid, False, s)[0]
            for c in _tick_pixels(xa, w):
                d.line([((c + 0.5) * s, 0), ((c + 0.5) * s, h * s)], fill=GRID_COLOR, width=gw)
            for r in _tick_pixels(ya, h, flip=True):
                d.line([(0, (r + 0.5) * s), (w * s, (r + 0.5) * s)], fill=GRID_COLOR, width=gw)
        for line in p.lines:
            color = COLORS.get(line.color, line.color)
            if line.marker is not None:
                r = 0.5 * (line.marker + MARKER_EDGE) * self.px * s
                for x, y in zip(*to_px(*line.read(0, line.n))):
                    if math.isfinite(x) and math.isfinite(y):
                        d.ellipse((x - r, y - r, x + r, y + r), fill=color)
                continue
            pen = self._pen(line.width, line.dashed, s)
            for points in line.pieces():
                for px, py in _runs(*to_px(*points)):
                    _stroke(d, px, py, color, *pen)
        for v in p.vlines:
            px = (v.x - xa.lo) * kx
            _stroke(d, np.array([px, px]), np.array([0.0, h * s]), COLORS.get(v.color, v.color),
                    *self._pen(v.width, v.dashed, s))
        return img.reduce(s)

    def _pen(self, width: float, dashed: bool, scale: float) -> tuple[int, tuple | None]:
        """Pixel width and dash pattern ``(on, off)`` (``None``: solid) of a line ``scale``
        times larger than the figure; matplotlib scales its dashes with the line width."""
        dash = tuple(v * width * self.px * scale for v in DASH) if dashed else None
        return max(1, int(round(width * self.px * scale))), dash

    def _frame(self, draw, image, p: Panel, ax, box) -> None:
        """Spines, ticks, tick labels, axis labels and the title of a panel."""
        x0, y0, x1, y1 = box
        xa, ya = ax
        f = self.tick_font
        lw = max(1, int(round(SPINE_WIDTH * self.px)))
        draw.rectangle((x0 - lw, y0 - lw, x1, y1), outline="black", width=lw)
        tl, pad = TICK_LENGTH * self.px, TICK_PAD * self.px
        for c, label in zip(_tick_pixels(xa, x1 - x0), xa.labels):
            x = x0 + c
            draw.line([(x, y1), (x, y1 + tl)], fill="black", width=lw)
            draw.text((x + 0.5, y1 + tl + pad), label, font=f, fill="black", anchor="ma")
        for r, label in zip(_tick_pixels(ya, y1 - y0, flip=True), ya.labels):
            y = y0 + r
            draw.line([(x0 - 1 - tl, y), (x0 - 1, y)], fill="black", width=lw)
            draw.text((x0 - tl - pad, y + 0.5), label, font=f, fill="black", anchor="rm")
        text_h = _Text("0", f).height
        if xa.exponent is not None:
            draw.text((x1, y1 + tl + pad + text_h), _exponent_text(xa.exponent), font=f,
                      fill="black", anchor="ra")
        if ya.exponent is not None:
            draw.text((x0, y0 - 2 * self.px), _exponent_text(ya.exponent), font=f,
                      fill="black", anchor="ld")
        if p.title:
            draw.text(((x0 + x1) / 2, y0 - TITLE_PAD * self.px), p.title,
                      font=self.title_font, fill="black", anchor="md")
        if p.xlabel:
            draw.text(((x0 + x1) / 2, y1 + tl + pad + text_h + LABEL_PAD * self.px), p.xlabel,
                      font=f, fill="black", anchor="ma")
        if p.ylabel:
            ylab = max((_Text(s, f).width for s in ya.labels), default=0.0)
            right = x0 - tl - pad - ylab - LABEL_PAD * self.px
            _vertical_text(image, p.ylabel, f, right, (y0 + y1) / 2)

    def _legend(self, draw, p: Panel, box) -> None:
        """The labelled lines of a panel in a framed box in its upper right corner."""
        entries = [(line.color, line.width, line.dashed, line.marker, line.label)
                   for line in p.lines if line.label]
        entries += [(v.color, v.width, v.dashed, None, v.label) for v in p.vlines if v.label]
        if not entries:
            return
        f, fs = self.legend_font, LEGEND_SIZE * self.px
        row_h = _Text("0", f).height
        text_w = max(_Text(e[4], f).width for e in entries)
        border, spacing = LEGEND_BORDER * fs, LEGEND_SPACING * fs
        handle, text_pad = LEGEND_HANDLE * fs, LEGEND_TEXT_PAD * fs
        w = 2 * border + handle + text_pad + text_w
        h = 2 * border + len(entries) * row_h + (len(entries) - 1) * spacing
        x1, y0 = box[2] - LEGEND_AXES_PAD * fs, box[1] + LEGEND_AXES_PAD * fs
        x0, y1 = x1 - w, y0 + h
        draw.rounded_rectangle((x0, y0, x1, y1), radius=0.2 * fs,
                               fill=(255, 255, 255, int(255 * LEGEND_ALPHA)),
                               outline=LEGEND_FRAME, width=1)
        for k, (color, width, dashed, marker, label) in enumerate(entries):
            yc = y0 + border + k * (row_h + spacing) + row_h / 2
            hx0, hx1 = x0 + border, x0 + border + handle
            c = COLORS.get(color, color)
            if marker is not None:
                r = 0.5 * (marker + MARKER_EDGE) * self.px
                xc = (hx0 + hx1) / 2
                draw.ellipse((xc - r, yc - r, xc + r, yc + r), fill=c)
            else:
                _stroke(draw, np.array([hx0, hx1]), np.array([yc, yc]), c,
                        *self._pen(width, dashed, 1.0))
            draw.text((hx1 + text_pad, yc), label, font=f, fill="black", anchor="lm")


def _tick_pixels(axis: Axis, length: int, *, flip: bool = False) -> np.ndarray:
    """The pixel column (row, counted from the top with ``flip``) of each tick of ``axis``."""
    frac = (np.asarray(axis.ticks, dtype=float) - axis.lo) / (axis.hi - axis.lo)
    if flip:
        frac = 1.0 - frac
    return np.clip(np.floor(frac * length), 0, length - 1).astype(int)


def _vertical_text(image: Image.Image, text: str, font, right: float, center_y: float) -> None:
    """``text`` turned a quarter left, its right edge at ``right``, centred on ``center_y``."""
    t = _Text(text, font)
    strip = Image.new("L", (int(math.ceil(t.width)) + 2, int(math.ceil(t.height)) + 2), 0)
    ImageDraw.Draw(strip).text((1, 1), text, font=font, fill=255, anchor="la")
    strip = strip.transpose(Image.Transpose.ROTATE_90)
    x = int(round(right - strip.width))
    y = int(round(center_y - strip.height / 2))
    image.paste((0, 0, 0), (x, y, x + strip.width, y + strip.height), strip)


def _runs(px: np.ndarray, py: np.ndarray):
    """The stretches of consecutive finite points (gaps at NaN), each of two points or more."""
    good = np.isfinite(px) & np.isfinite(py)
    if good.all():
        if len(px) >= 2:
            yield px, py
        return
    edges = np.flatnonzero(np.diff(np.concatenate(([0], good.view(np.int8), [0]))))
    for a, b in zip(edges[::2], edges[1::2]):
        if b - a >= 2:
            yield px[a:b], py[a:b]


def _stroke(draw: ImageDraw.ImageDraw, px: np.ndarray, py: np.ndarray, color, width: int,
            dash: tuple[float, float] | None) -> None:
    """A polyline of finite points, solid or dashed (``dash``: on and off lengths)."""
    if dash:
        for run in _dashes(px, py, dash):
            _polyline(draw, run, color, width)
    else:
        _polyline(draw, _distinct(px, py), color, width)


def _distinct(px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points of a polyline that enter another (supersampled) pixel, and its last point.

    A rotor that stays put (levitated, or locked in a trapped mode as seen in the
    rotating frame) repeats its pixel for thousands of steps; the line through the
    points kept differs from the whole line by less than a supersampled pixel.
    """
    qx, qy = np.floor(px), np.floor(py)
    keep = np.empty(len(px), dtype=bool)
    keep[0] = keep[-1] = True
    keep[1:-1] = (qx[1:-1] != qx[:-2]) | (qy[1:-1] != qy[:-2])
    return px[keep], py[keep]


def _dashes(px: np.ndarray, py: np.ndarray, pattern: tuple[float, float]):
    """The dashes (``on`` drawn, ``off`` left out, in pixels) of a polyline."""
    on, off = pattern
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))))
    total, period = float(s[-1]), on + off
    out = []
    start = 0.0
    while start < total and period > 0:
        end = min(start + on, total)
        inner = np.flatnonzero((s > start) & (s < end))
        xs = np.concatenate(([np.interp(start, s, px)], px[inner], [np.interp(end, s, px)]))
        ys = np.concatenate(([np.interp(start, s, py)], py[inner], [np.interp(end, s, py)]))
        out.append((xs, ys))
        start += period
    return out


def _polyline(draw: ImageDraw.ImageDraw, run, color, width: int) -> None:
    px, py = run
    xy = np.column_stack((px, py)).ravel().tolist()
    draw.line(xy, fill=color, width=width, joint=None)
