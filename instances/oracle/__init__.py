"""The regression oracle: its suite of small farms with proven optima (suite), the sub-farms it is built from
(crop), and its committed data (``data/``)."""
