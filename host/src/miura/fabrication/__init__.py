"""Fabrication outputs of a design: the flat crease pattern and the folded tube.

crease_pattern  the sheet's lines (mountain, valley, cut) from model.md section 1
svg_writer      the pattern as SVG in mm, with a legend
dxf_writer      the pattern as DXF, one layer per line kind
folded_mesh     the tube folded to a folding angle, as a triangle mesh
mesh_io         STL (binary, ASCII) and OBJ writers and readers
mesh_topology   welding and edge counts: is the mesh closed
preview         PNG previews of both (matplotlib)
"""
