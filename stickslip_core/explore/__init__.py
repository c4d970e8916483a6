"""Explore stored atlases in a web browser: maps to hover and click, a cell recomputed from its
stored scene, a box over a map written as a finer scene.

``views``: an atlas as the page sees it (maps as arrays, cells, recomputation, box scenes);
``jobs``: recomputations and box sweeps in worker processes, cancellable; ``server``: the local
HTTP server (loopback only, a token on every request, Host and Origin checked). The page is
plain HTML and JavaScript in ``static/``, served from the package: no network, no CDN.
"""
