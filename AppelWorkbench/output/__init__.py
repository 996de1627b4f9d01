"""Writers of drawings: SVG, PNG previews, HPGL, and the plotter sender. No FreeCAD here."""
