"""The page views a ShadedView owns: its one symbol view and optional part view, found by back links.

Each owned view carries a dynamic link `AppelShadedView` to its ShadedView, so views recompute
after it and page -> view -> ShadedView -> sources has no cycle.
"""

import FreeCAD

from . import techdraw


def owned_views(obj):
    """The page views that belong to this ShadedView (symbol first, then part views)."""
    views = [o for o in obj.InList if getattr(o, techdraw.VIEW_PROPERTY, None) == obj]
    return sorted(views, key=lambda v: 0 if v.isDerivedFrom("TechDraw::DrawViewSymbol") else 1)


def page_of(obj):
    for v in owned_views(obj):
        for p in v.InList:
            if p.isDerivedFrom("TechDraw::DrawPage"):
                return p
    return None


def own_view(view, obj):
    if techdraw.VIEW_PROPERTY not in view.PropertiesList:
        view.addProperty("App::PropertyLink", techdraw.VIEW_PROPERTY, "Appel", "The ShadedView this view shows")
    setattr(view, techdraw.VIEW_PROPERTY, obj)


def update_owned_views(obj, result):
    page = page_of(obj)
    for v in owned_views(obj):
        if v.isDerivedFrom("TechDraw::DrawViewSymbol"):
            techdraw.update_symbol_view(v, result.drawing)
        elif v.isDerivedFrom("TechDraw::DrawViewPart"):
            _update_part_view(v, obj, result)
    if page is not None:
        if abs(page.Scale - result.transform.scale) > 1e-12:
            page.Scale = float(result.transform.scale)   # views the user adds at "Page" scale match ours
        want = techdraw.scale_text(result.transform.scale)
        texts = page.Template.EditableTexts
        if texts.get("FC-SC") not in (None, want):
            texts = dict(texts)
            texts["FC-SC"] = want
            page.Template.EditableTexts = texts


def symbol_view(obj):
    for v in owned_views(obj):
        if v.isDerivedFrom("TechDraw::DrawViewSymbol"):
            return v
    return None


def page_point(obj, picture_xy):
    """Page position (mm, y up) of a picture-frame point: sym centre - size/2 + pageFromPicture(p)."""
    sym = symbol_view(obj)
    s, off, size = obj.RenderScale, obj.PictureOffset, obj.DrawingSize
    return (sym.X.Value - size.x / 2 + off.x + s * picture_xy[0],
            sym.Y.Value - size.y / 2 + off.y + s * picture_xy[1])


def add_part_view(obj, page):
    """A DrawViewPart of the same projection, placed exactly under the shaded view on recompute."""
    v = obj.Document.addObject("TechDraw::DrawViewPart", obj.Name + "Part")
    v.Label = obj.Label + " (part view)"
    v.Source = list(obj.Sources)
    page.addView(v)
    own_view(v, obj)
    obj.touch()
    return v


def _update_part_view(v, obj, result):
    import numpy as np
    cam = result.camera
    _, x, _, z = cam.frame()
    v.Source = list(obj.Sources)
    v.Direction = FreeCAD.Vector(*map(float, z))
    v.XDirection = FreeCAD.Vector(*map(float, x))
    v.ScaleType = "Custom"
    v.Scale = float(result.transform.scale)
    if cam.is_perspective:
        # TechDraw's own perspective (Perspective/Focus) frames are not pinned down against ours: say
        # so rather than place a view that does not match.
        result.notes.append("the part view needs an orthographic camera; it is hidden while Perspective is on")
        obj.Notes = list(obj.Notes) + [result.notes[-1]]
        v.Visibility = False
        return
    v.Visibility = True
    # TechDraw centres a part view on the centre of the shape's extent in the view frame.
    p = cam.project(result.scene.vertices[np.unique(result.scene.loop_verts)])
    c = 0.5 * (p.min(axis=0) + p.max(axis=0))
    v.X, v.Y = page_point(obj, c)


def remove_shaded_view(obj, keep_page=False):
    """Delete a ShadedView with the page views it owns (and its page when nothing else is on it)."""
    doc = obj.Document
    page = page_of(obj)
    for v in owned_views(obj):
        if page is not None:
            page.removeView(v)
        doc.removeObject(v.Name)
    if page is not None and not keep_page and not page.Views:
        tpl_name = page.Template.Name if page.Template is not None else None
        doc.removeObject(page.Name)
        if tpl_name and doc.getObject(tpl_name) is not None:   # TechDraw may take its template along
            doc.removeObject(tpl_name)
    doc.removeObject(obj.Name)
