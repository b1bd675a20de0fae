"""The explorer's page (Panel on a Bokeh server, or in a notebook) over softwet.explore.engine.

Sliders for theta_Y^0, ell_ec / R (log), gamma_SV^1 / gamma_SL^1, lam_inf and the geometry; each
release of a slider solves the mesoscopic equilibrium (Engine.solve: warm-started from the
nearest converged state) off the event loop and redraws: the drop and the substrate (h + xi
and xi against x, the whole drop and the ridge), the displacements xi and u - (lam_inf - 1) X,
the stretch lam, and theta_L against ell_ec / r with the Young (rigid) and Neumann (local
tensions at the tip) angles. A parameter the model refuses shows its message instead.

The readout element ``#sw-readout`` carries the parameters solved for and theta_L as data
attributes (the browser test reads them; docs/explorer.md).
"""

from __future__ import annotations

import asyncio
import contextlib
import html
import math
import signal
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Range1d, Span
from bokeh.plotting import figure

from softwet.explore.engine import Controls, Engine, View
from softwet.parameters import specs

#: decimals of theta_L on the page (the browser test compares to them)
DIGITS = 3

#: the softness slider moves log10(ell_ec / R) in these steps
LOG_STEP = 0.05

#: one solve at a time, off the event loop, so that the page can say "computing"
_EXECUTOR = ThreadPoolExecutor(max_workers=1, thread_name_prefix="softwet-explore")

_LABELS = {"theta_Y0": "θ_Y⁰ (deg)", "sv_over_sl": "γ_SV¹ / γ_SL¹", "lam_inf": "λ∞"}
_STEPS = {"theta_Y0": 0.1, "sv_over_sl": 0.05, "lam_inf": 0.01}


def _figure(title: str, x_label: str, y_label: str, **kw: Any) -> Any:
    fig = figure(title=title, height=260, sizing_mode="stretch_width", tools="pan,wheel_zoom,"
                 "box_zoom,reset,save", toolbar_location="right", **kw)
    fig.xaxis.axis_label, fig.yaxis.axis_label = x_label, y_label
    return fig


class ExplorerPage:
    """One browser session's page: widgets, figures and the request loop."""

    def __init__(self, engine: Engine, controls: Controls) -> None:
        self.engine = engine
        spec = specs(Controls)
        self.sliders = {
            name: pn.widgets.FloatSlider(label=_LABELS[name], start=spec[name].lo,
                                         end=spec[name].hi, step=_STEPS[name],
                                         value=getattr(controls, name), sizing_mode="stretch_width")
            for name in ("theta_Y0", "sv_over_sl", "lam_inf")}
        lo, hi = (math.log10(spec["ell_ec"].lo), math.log10(spec["ell_ec"].hi))
        self.softness = pn.widgets.FloatSlider(
            label="log₁₀(ℓ_ec / R)", start=lo, end=hi, step=LOG_STEP,
            value=round(math.log10(controls.ell_ec), 6), sizing_mode="stretch_width")
        self.geometry = pn.widgets.RadioButtonGroup(label="geometry",
                                                    options=list(spec["geometry"].choices),
                                                    value=controls.geometry)
        for w in (*self.sliders.values(), self.softness):
            w.param.watch(self._changed, "value_throttled")
        self.geometry.param.watch(self._changed, "value")
        self.status = pn.pane.HTML("", sizing_mode="stretch_width")
        self.alert = pn.pane.Alert("", alert_type="danger", visible=False,
                                   sizing_mode="stretch_width")
        self.readout = pn.pane.HTML("", sizing_mode="stretch_width")
        self._figures()
        self._pending: Controls | None = None
        self.doc = pn.state.curdoc  # the session's document (None outside a server)
        self._busy = False

    # -- widgets -> controls ---------------------------------------------------------------
    def controls(self) -> Controls:
        # rounded to the slider's grid: the browser's float steps carry round-off
        ell_ec = 10.0 ** round(self.softness.value, 6)
        return Controls(ell_ec=ell_ec, geometry=self.geometry.value,
                        **{k: round(w.value, 6) for k, w in self.sliders.items()})

    async def _changed(self, *events: Any) -> None:
        """Solve for the latest slider values; moves made meanwhile coalesce into one."""
        self._pending = self.controls()
        if self._busy:
            return
        self._busy = True
        loop = asyncio.get_running_loop()
        try:
            while self._pending is not None:
                target, self._pending = self._pending, None
                self.status.object = "<i>computing…</i>"
                try:
                    view = await loop.run_in_executor(_EXECUTOR, self.engine.solve, target)
                except Exception as err:  # any failure shows on the page, not only in a log
                    view = View(target, message=f"The computation failed: "
                                                f"{type(err).__name__}: {err}")
                await self._show_locked(view)
        finally:
            self._busy = False

    async def _show_locked(self, view: View) -> None:
        """``show`` under the server's document lock: the figures are Bokeh models, which
        may change only inside it (Panel's own widgets sync by themselves). In a notebook there
        is no server session and no lock."""
        doc = self.doc
        if doc is None or doc.session_context is None:
            self.show(view)
            return
        done = asyncio.get_running_loop().create_future()

        def locked() -> None:
            try:
                self.show(view)
            finally:
                done.set_result(None)

        doc.add_next_tick_callback(locked)
        await done

    # -- figures -----------------------------------------------------------------------------
    def _figures(self) -> None:
        self.src = ColumnDataSource({k: [] for k in ("x", "surface", "xi", "u_rel")})
        self.src_mid = ColumnDataSource({"x_mid": [], "lam": []})
        self.src_curve = ColumnDataSource({"s": [], "theta": []})
        self.src_now = ColumnDataSource({"s": [], "theta": []})
        drop = _figure("drop and substrate", "x", "height")
        ridge = _figure("the ridge at the contact line", "x", "height",
                        x_range=Range1d(0, 1), y_range=Range1d(0, 1))
        for fig in (drop, ridge):
            fig.varea("x", y1="xi", y2="surface", source=self.src, fill_color="#9ecae1",
                      fill_alpha=0.6)
            fig.line("x", "surface", source=self.src, color="#08519c", line_width=2,
                     legend_label="h + ξ (liquid)")
            fig.line("x", "xi", source=self.src, color="#8c510a", line_width=2,
                     legend_label="ξ (substrate)")
            fig.legend.location = "top_left"
        self.ridge = ridge
        disp = _figure("displacements", "x", "displacement")
        disp.line("x", "xi", source=self.src, color="#8c510a", line_width=2, legend_label="ξ")
        disp.line("x", "u_rel", source=self.src, color="#35978f", line_width=2,
                  legend_label="u − (λ∞ − 1) X")
        stretch = _figure("surface stretch", "x", "λ")
        stretch.line("x_mid", "lam", source=self.src_mid, color="#762a83", line_width=2,
                     legend_label="λ")
        self.lam_inf_line = Span(dimension="width", line_dash="dashed", line_color="gray")
        stretch.add_layout(self.lam_inf_line)
        theta = _figure("liquid angle θ_L; dashed: Young θ_Y(λ∞), the rigid limit; dotted: "
                        "Neumann's balance of the tip's tensions, the soft limit", "ℓ_ec / r",
                        "θ (deg)", x_axis_type="log",
                        y_range=Range1d(0, 1))
        self.young = Span(dimension="width", line_dash="dashed", line_color="black")
        self.neumann = Span(dimension="width", line_dash="dotted", line_color="firebrick",
                            line_width=2)
        theta.add_layout(self.young)
        theta.add_layout(self.neumann)
        theta.line("s", "theta", source=self.src_curve, color="#08519c")
        theta.scatter("s", "theta", source=self.src_curve, color="#08519c", size=5,
                      legend_label="θ_L (states visited)")
        theta.scatter("s", "theta", source=self.src_now, color="#e6550d", size=11,
                      legend_label="θ_L now")
        theta.legend.location = "bottom_left"
        self.theta = theta
        self.figs = (drop, ridge, disp, stretch, theta)

    def show(self, view: View) -> None:
        """Put a view on the page (the figures keep the last equilibrium on a refusal)."""
        c = view.controls
        if not view.ok:
            self.alert.object = html.escape(view.message)
            self.alert.visible = True
            self.status.object = f"no equilibrium ({view.seconds:.2f} s)"
            self.readout.object = _readout(view)
            return
        self.alert.visible = False
        res = view.result
        self.src.data = {"x": res.x, "surface": res.h + res.xi, "xi": res.xi, "u_rel": res.u_rel}
        self.src_mid.data = {"x_mid": res.x_mid, "lam": res.lam}
        self.lam_inf_line.location = c.lam_inf
        self.young.location = res.theta_Y_inf_deg
        self.neumann.location = res.theta_neumann_deg
        s, th = zip(*view.curve, strict=True) if view.curve else ((), ())
        self.src_curve.data = {"s": list(s), "theta": list(th)}
        self.src_now.data = {"s": [res.ell_ec_over_r], "theta": [res.theta_L_deg]}
        self._zoom(res)
        # the angles' axis holds the curve and both limits (a Span does not widen the range)
        angles = [*th, res.theta_L_deg, res.theta_Y_inf_deg, res.theta_neumann_deg]
        lo, hi = min(angles), max(angles)
        pad = 0.08 * (hi - lo) + 0.05
        self.theta.y_range.update(start=lo - pad, end=hi + pad)
        self.status.object = (f"solved in {view.seconds:.2f} s on the server ({view.start}; "
                              f"{view.iterations} Newton iterations)")
        self.readout.object = _readout(view)

    def _zoom(self, res: Any) -> None:
        """The ridge's window: 3 ell_ec (its Winkler width) either side of the contact line, at
        least the film's contact-line zone, at most 0.6 r."""
        h_a = res.params.h_a
        w = min(max(3 * res.ell_ec, 40 * h_a), 0.6 * res.r)
        x0 = res.r
        sel = np.abs(res.x - x0) <= w
        lo = float(min(res.xi[sel].min(), 0.0))
        hi = float((res.h + res.xi)[sel].max())
        pad = 0.05 * (hi - lo) or 1e-6
        self.ridge.x_range.update(start=x0 - w, end=x0 + w)
        self.ridge.y_range.update(start=lo - pad, end=hi + pad)

    def layout(self) -> Any:
        side = pn.Column(
            pn.pane.Markdown("### softwet explorer\nThe mesoscopic (Winkler) model, "
                             "docs/explorer.md"),
            self.sliders["theta_Y0"], self.softness, self.sliders["sv_over_sl"],
            self.sliders["lam_inf"], self.geometry, self.status, self.alert, self.readout,
            width=340)
        d, r, disp, st, th = self.figs
        main = pn.Column(pn.Row(d, r, sizing_mode="stretch_width"),
                         pn.Row(disp, st, sizing_mode="stretch_width"),
                         pn.Row(th, sizing_mode="stretch_width"), sizing_mode="stretch_width")
        return pn.Row(side, main, sizing_mode="stretch_width")


def _readout(view: View) -> str:
    """The numbers, and data attributes with the exact parameters solved for (for tests)."""
    c = view.controls
    attrs = {"theta-y0": c.theta_Y0, "ell-ec": c.ell_ec, "sv-over-sl": c.sv_over_sl,
             "lam-inf": c.lam_inf, "geometry": c.geometry}
    rows = [("ℓ_ec / R", f"{c.ell_ec:.4g}")]
    if view.ok:
        res = view.result
        attrs["theta-l"] = f"{res.theta_L_deg:.{DIGITS}f}"
        rows = [("θ_L", f"<b id='sw-theta-l'>{res.theta_L_deg:.{DIGITS}f}</b>°"),
                ("Young θ_Y(λ∞) (rigid limit)", f"{res.theta_Y_inf_deg:.{DIGITS}f}°"),
                ("Neumann (tip tensions)", f"{res.theta_neumann_deg:.{DIGITS}f}°"),
                ("ℓ_ec / r", f"{res.ell_ec_over_r:.4g}"), ("r", f"{res.r:.4g}"),
                ("ridge height", f"{res.ridge_height:.3g}"),
                ("λ_SL, λ_SV", f"{res.lam_SL:.4f}, {res.lam_SV:.4f}"), *rows,
                ("γ_SV¹ / γ_LV", f"{res.params.surface.gamma_SV1:.4g}")]
    else:
        attrs["theta-l"] = ""
        rows = [("θ_L", "<b id='sw-theta-l'>—</b>"), *rows]
    data = " ".join(f'data-{k}="{html.escape(str(v))}"' for k, v in attrs.items())
    body = "".join(f"<tr><td>{k}</td><td style='text-align:right'>{v}</td></tr>"
                   for k, v in rows)
    return f'<div id="sw-readout" {data}><table style="width:100%">{body}</table></div>'


def app(controls: Controls | None = None, engine: Engine | None = None) -> Any:
    """The explorer page for a notebook (after ``pn.extension()``) or a server session; the
    first equilibrium is solved here (a cold start without a warm ``engine``)."""
    engine = engine or Engine()
    page = ExplorerPage(engine, controls or Controls())
    page.show(engine.solve(page.controls()))
    return page.layout()


def serve(port: int = 5006, controls: Controls | None = None, show: bool = False,
          ready: Callable[[], None] | None = None) -> None:
    """Serve the explorer at http://127.0.0.1:port/ until interrupted. The start state is solved
    before the server listens (a geometry first visited later starts cold); ``ready`` is called
    once it listens."""
    engine = Engine()
    controls = controls or Controls()
    engine.warm(controls)
    origins = [f"127.0.0.1:{port}", f"localhost:{port}"]
    # no Location model (the page does not use the URL): when the browser reports its location
    # after loading, Panel clears the session's cache of stylesheet models, and each HTML
    # pane's next update then sends its stylesheets again as new models, on which the browser
    # restyles and lays out the whole page before it shows the first answer (docs/explorer.md,
    # "Response time")
    server = pn.serve(lambda: app(controls, engine), port=port, address="127.0.0.1",
                      websocket_origin=origins, show=False, start=False, location=False,
                      title="softwet explorer", verbose=False)
    server.start()
    if ready is not None:
        ready()
    if show:
        server.io_loop.add_callback(server.show, "/")
    # Ctrl-C and SIGTERM stop the loop from inside it: an exception raised by a signal handler
    # can land in a callback that swallows it, and the server would go on
    loop = server.io_loop.asyncio_loop
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            loop.add_signal_handler(sig, server.io_loop.stop)  # not on Windows, main thread only
    try:
        server.io_loop.start()
    finally:
        server.stop()
