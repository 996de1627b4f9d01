"""Self-tests of the Appel workbench for FreeCAD's test framework (registered in Init.py): quick, headless."""

import unittest

import FreeCAD


class TestShadedViewSelf(unittest.TestCase):
    def setUp(self):
        self.doc = FreeCAD.newDocument("AppelSelfTest")

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def test_shaded_view_of_a_box_fills_its_page(self):
        from AppelWorkbench.app import features, techdraw
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        sv = features.make_shaded_view([box], scale=2.0)
        self.assertEqual(sv.Status, "ok")
        page = features.page_of(sv)
        self.assertEqual(len(techdraw.symbol_views(page)), 1)
        self.assertEqual(page.Template.EditableTexts["FC-SC"], "2:1")
        self.assertIn("viewBox", features.symbol_view(sv).Symbol)

    def test_bad_input_is_a_one_line_error(self):
        from AppelWorkbench.app import features
        from AppelWorkbench.engine.errors import InputError
        with self.assertRaises(InputError):
            features.make_shaded_view([])


class TestSymbolSizing(unittest.TestCase):
    def test_symbol_is_96_dpi_px_over_a_millimetre_viewbox(self):
        from AppelWorkbench.app import techdraw
        from AppelWorkbench.engine.drawing import Drawing
        svg = techdraw.symbol_svg(Drawing(25.4, 10.0))
        self.assertIn('width="96.0000"', svg)
        self.assertIn('viewBox="0 0 25.4000 10.0000"', svg)
