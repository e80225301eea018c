"""Farm geometry: field polygons to working lines and the passable graph (pipeline), the graph and d* (graph),
the Farm (farm), and the local metric frame of a GIS farm (crs)."""
