"""
The map environment: a Nav2 map file and zone mask (or polygons), planned at robot scale.

- ``mapfile``: map_server YAML + PGM/PNG -> occupancy values, cell <-> metre geometry;
- ``zones``: zone masks with a value -> name table, or polygons in map metres;
- ``lattice``: the robot-scale state lattice (inflation, 8/16 headings, edge features);
- ``planner``: exact Dijkstra on it, paths in map metres at ``path_spacing``;
- ``scenario`` / ``loader``: the ``environment: map`` scenario and its file format;
- ``mask``: the learned per-cell cost mask for Nav2's keepout / preferred-lanes filter;
- ``contexts``: one belief across start-goal pairs; ``pair_journal``: their journal lines.
"""
