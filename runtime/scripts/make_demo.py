#!/usr/bin/env python3
"""Writes demo.json: a small landscape in watercolor, oil and charcoal that also shows stroke
interactions (§6): contrasting oil strokes smearing into the wet oil hills, watercolor washes
crossing each other, and finger smudges (tool "smudge") over charcoal and oil.
Deterministic (seeded); rerun after editing to regenerate the script."""
import json
import math
import random

rng = random.Random(4)
strokes = []


def add(medium, color, points, width=None, pressure=None, smear=None):
    s = {"medium": medium, "color": color, "tool": "paint", "seed": len(strokes)}
    if width:
        s["width"] = width
    if smear is not None:
        s["smear"] = smear
    if pressure:
        s["points"] = [[round(x, 1), round(y, 1), round(p, 2)] for (x, y), p in zip(points, pressure)]
    else:
        s["points"] = [[round(x, 1), round(y, 1)] for x, y in points]
    strokes.append(s)


def finger(medium, points, width):
    """A smudge: no colour, the finger drags the paint it starts in along its path."""
    strokes.append({"medium": medium, "tool": "smudge", "seed": len(strokes), "width": width,
                    "points": [[round(x, 1), round(y, 1)] for x, y in points]})


def wave(x0, x1, y, amp, phase, n=12):
    return [(x0 + (x1 - x0) * i / (n - 1), y + amp * math.sin(phase + 2.5 * i / (n - 1))) for i in range(n)]


def line(p, q, n=6, bend=0.0):
    """n points from p to q, bowed sideways by `bend` px at the middle."""
    (x0, y0), (x1, y1) = p, q
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    nx, ny = -dy / length, dx / length
    return [(x0 + dx * t + nx * bend * math.sin(math.pi * t), y0 + dy * t + ny * bend * math.sin(math.pi * t))
            for t in (i / (n - 1) for i in range(n))]


# Sky: broad watercolor washes, short enough to overlap (and smear) like a real wash.
for i, y in enumerate([50, 85, 120, 155, 190]):
    for j in range(2):
        x0 = 20 + 380 * j + rng.uniform(-10, 10)
        add("watercolor", ["#3a6fb0", "#4f86c6", "#5f92cc", "#7aa6d6", "#8fb4dc"][i],
            wave(x0, x0 + 400, y + rng.uniform(-6, 6), 10, rng.uniform(0, 3)), width=40)
# Clouds lifted out of the wet sky: pale watercolor strokes dragged through the washes
# (watercolor into wet watercolor: the blue is pulled along and thinned).
for k, (x, y) in enumerate([(60, 120), (250, 78), (420, 150)]):
    add("watercolor", "#f6f2ec", line((x, y), (x + 170, y - 14), 6, 6), width=24)
# Sun rays: warm watercolor pulled down and out of the wet sky; each stroke drags blue
# along with it, fading into its own colour below the sky.
for k, (c, ex) in enumerate(zip(["#c8503a", "#d07a20", "#b83a60", "#d07a20"], [520, 590, 665, 745])):
    sx = 615 + 14 * k
    add("watercolor", c, line((sx, 150), (ex, 262 - 6 * abs(k - 1.5)), 6, 5 - 3 * k), width=24 + 2 * (k % 2))
# Sun: a spiral of oil laid on top (no smear), then a finger drags its paint out to the right.
add("oil", "#e0a030", [(640 + (30 - 2.6 * t) * math.cos(t * 0.7), 105 + (30 - 2.6 * t) * math.sin(t * 0.7))
                       for t in range(0, 11)], width=24, smear=False)
finger("oil", line((628, 100), (760, 128), 6, -6), 26)
# Far hills: watercolor; near hills: wet oil.
add("watercolor", "#6a8f5a", wave(20, 420, 300, 30, 0.3, 16), width=40)
add("watercolor", "#58804c", wave(360, 780, 290, 25, 1.5, 16), width=40)
for i in range(4):
    add("oil", ["#2f6b2a", "#3d7d33", "#4a8a3c", "#356f2e"][i],
        wave(20 + 40 * i, 780 - 30 * i, 360 + 25 * i, 18, i * 0.9, 16), width=34)
# Flowers and a stream in contrasting oil, pulled up across the wet green hills: each
# drags streaks of green along itself that fade over its trailing part.
for k, (x, c) in enumerate([(300, "#c8302a"), (345, "#d84a30"), (390, "#c02838")]):
    add("oil", c, line((x, 480), (x + 40, 330), 6, 8 - 8 * k), width=22)
for k, x in enumerate((640, 690)):
    add("oil", "#e8c84a", line((x, 470), (x - 30, 335), 6, -6), width=22)
add("oil", "#8cc0e0", line((470, 500), (505, 320), 8, 18), width=30)
# Tree trunks: charcoal.
for x in (150, 230, 560):
    pts = [(x + rng.uniform(-3, 3), 520 - 20 * k) for k in range(9)]
    add("charcoal", "#2a2118", pts, width=12, pressure=[0.5 + 0.06 * k for k in range(9)])
# Foliage: oil dabs (short curved strokes) set on top of the hills without smearing.
for x in (150, 230, 560):
    for k in range(5):
        a = rng.uniform(0, 2 * math.pi)
        cx, cy = x + rng.uniform(-35, 35), 330 + rng.uniform(-30, 25)
        pts = [(cx + 22 * math.cos(a + t * 0.25), cy + 22 * math.sin(a + t * 0.25)) for t in range(8)]
        add("oil", rng.choice(["#1f5a24", "#2d7a2f", "#4c9a3a", "#6aa84f"]), pts, width=18, smear=False)
# Grass: charcoal flicks with pressure.
for k in range(10):
    x = 40 + 75 * k + rng.uniform(-10, 10)
    pts = [(x + 3 * t + 0.4 * t * t, 580 - 9 * t) for t in range(8)]
    add("charcoal", "#3b4a2a", pts, width=8, pressure=[1 - 0.1 * t for t in range(8)])
# Cast shadows: a broad charcoal mark at each trunk's foot, smudged sideways with a finger.
for x in (150, 230, 560):
    add("charcoal", "#2a2620", line((x - 12, 524), (x + 34, 528), 4), width=22)
    finger("charcoal", line((x + 4, 524), (x + 100, 536), 5, 3), 26)
# A path: watercolor ochre, drawn as SVG (smears into the hill and grass it crosses).
strokes.append({"medium": "watercolor", "color": "#b08850", "seed": len(strokes), "width": 30,
                "svg": "M 420 590 C 430 520 380 470 400 420"})
# Fingers through the wet oil: the hills' lower edge dragged down into the meadow.
for x, y in ((110, 385), (735, 370)):
    finger("oil", line((x, y), (x + 12, y + 100), 5), 30)

script = {"version": 1, "canvas": {"width": 800, "height": 600, "background": "#f4efe4"}, "strokes": strokes}
with open(__file__.replace("make_demo.py", "demo.json"), "w") as f:
    json.dump(script, f, indent=1)
print(len(strokes), "strokes")
