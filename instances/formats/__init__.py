"""File formats and input hardening: the JSON formats (io), farm files (farmio), the checks of numbers read from
files (numbers), safe output writing (outputs), the farm cache (cache), CARPLIB files (carp), GeoJSON in
(geojson_in) and out (geojson_out)."""
