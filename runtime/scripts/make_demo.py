#!/usr/bin/env python3
"""Writes demo.json: a small landscape of 40+ strokes in watercolor, oil and charcoal.
Deterministic (seeded); rerun after editing to regenerate the script."""
import json
import math
import random

rng = random.Random(4)
strokes = []


def add(medium, color, points, width=None, pressure=None):
    s = {"medium": medium, "color": color, "tool": "paint", "seed": len(strokes)}
    if width:
        s["width"] = width
    if pressure:
        s["points"] = [[round(x, 1), round(y, 1), round(p, 2)] for (x, y), p in zip(points, pressure)]
    else:
        s["points"] = [[round(x, 1), round(y, 1)] for x, y in points]
    strokes.append(s)


def wave(x0, x1, y, amp, phase, n=12):
    return [(x0 + (x1 - x0) * i / (n - 1), y + amp * math.sin(phase + 2.5 * i / (n - 1))) for i in range(n)]


# Sky: broad watercolor washes, short enough to overlap like a real wash.
for i, y in enumerate([50, 85, 120, 155, 190]):
    for j in range(2):
        x0 = 20 + 380 * j + rng.uniform(-10, 10)
        add("watercolor", ["#3a6fb0", "#4f86c6", "#5f92cc", "#7aa6d6", "#8fb4dc"][i],
            wave(x0, x0 + 400, y + rng.uniform(-6, 6), 10, rng.uniform(0, 3)), width=40)
# Sun: a spiral of oil.
add("oil", "#e0a030", [(640 + (34 - 3 * t) * math.cos(t * 0.6), 105 + (34 - 3 * t) * math.sin(t * 0.6))
                       for t in range(0, 10)], width=20)
# Far hills: watercolor; near hills: oil.
add("watercolor", "#6a8f5a", wave(20, 420, 300, 30, 0.3, 16), width=40)
add("watercolor", "#58804c", wave(360, 780, 290, 25, 1.5, 16), width=40)
for i in range(4):
    add("oil", ["#2f6b2a", "#3d7d33", "#4a8a3c", "#356f2e"][i],
        wave(20 + 40 * i, 780 - 30 * i, 360 + 25 * i, 18, i * 0.9, 16), width=34)
# Tree trunks: charcoal.
for x in (150, 230, 560):
    pts = [(x + rng.uniform(-3, 3), 520 - 20 * k) for k in range(9)]
    add("charcoal", "#2a2118", pts, width=12, pressure=[0.5 + 0.06 * k for k in range(9)])
# Foliage: oil dabs (short curved strokes).
for x in (150, 230, 560):
    for k in range(6):
        a = rng.uniform(0, 2 * math.pi)
        cx, cy = x + rng.uniform(-35, 35), 330 + rng.uniform(-30, 25)
        pts = [(cx + 22 * math.cos(a + t * 0.25), cy + 22 * math.sin(a + t * 0.25)) for t in range(8)]
        add("oil", rng.choice(["#1f5a24", "#2d7a2f", "#4c9a3a", "#6aa84f"]), pts, width=18)
# Grass: charcoal flicks with pressure.
for k in range(10):
    x = 40 + 75 * k + rng.uniform(-10, 10)
    pts = [(x + 3 * t + 0.4 * t * t, 580 - 9 * t) for t in range(8)]
    add("charcoal", "#3b4a2a", pts, width=8, pressure=[1 - 0.1 * t for t in range(8)])
# A path: watercolor ochre, drawn as SVG.
strokes.append({"medium": "watercolor", "color": "#b08850", "seed": len(strokes), "width": 30,
                "svg": "M 420 590 C 430 520 380 470 400 420"})

script = {"version": 1, "canvas": {"width": 800, "height": 600, "background": "#f4efe4"}, "strokes": strokes}
with open(__file__.replace("make_demo.py", "demo.json"), "w") as f:
    json.dump(script, f, indent=1)
print(len(strokes), "strokes")
