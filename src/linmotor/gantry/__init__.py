"""Two-axis gantries: X-Y paths, the contour error and cross-coupled contouring control.

``path`` (circles, polylines; each coordinate a one-axis reference), ``contour_law`` and ``loop``
(the compiled two-axis loop), ``sim`` (a run), ``metrics`` (contour and per-axis measures),
``scenario`` (``[[axes]]`` scenario files), ``figures``. See docs/gantry.md.
"""
