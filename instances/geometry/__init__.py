"""Farm geometry: field polygons to working lines and the passable graph (pipeline), the graph and d* (graph),
the Farm (farm), the local metric frame of a GIS farm (crs), and turns (curvature-bounded turns and the
drivable d per turn profile)."""
