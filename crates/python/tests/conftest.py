"""Shared helpers of the binding's tests."""

import numpy as np


def closest_actions(state, width, height, spiders, flies):
    """The ``closest`` rule of SPEC section 6 written in plain Python on the
    global state (``state()``): for each spider, each action in index order
    (Up y+1, Left x-1, Down y-1, Right x+1) that stays on the grid is scored
    by the Manhattan distance from where it leads to the nearest free fly;
    the smallest wins, ties going to the lowest action index."""
    s = np.asarray(state, dtype=np.float64)
    cells = [(round(s[2 * i] * width), round(s[2 * i + 1] * height)) for i in range(spiders)]
    base = 2 * spiders
    free = []
    for j in range(flies):
        x, y, active = s[base + 3 * j : base + 3 * j + 3]
        if active > 0.5:
            free.append((round(x * width), round(y * height)))
    moves = [(0, 1), (-1, 0), (0, -1), (1, 0)]
    actions = []
    for sx, sy in cells:
        best, choice = None, 0
        for a, (dx, dy) in enumerate(moves):
            nx, ny = sx + dx, sy + dy
            if not (0 <= nx < width and 0 <= ny < height):
                continue
            d = min(abs(nx - fx) + abs(ny - fy) for fx, fy in free)
            if best is None or d < best:
                best, choice = d, a
        actions.append(choice)
    return actions
