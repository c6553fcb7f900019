"""The studio page: a Vuetify layout whose controls are bound to trame state names.

Only layout lives here; what each state name means and the callbacks behind the buttons are in
:mod:`facer.studio.app`. Every control has an accessible name: a visible label (Vuetify
fields, buttons with text) or an ``aria-label`` (range inputs, the emotion plane, the image).
AU sliders are native ``<input type="range">`` elements (keyboard and screen-reader friendly
out of the box, with an ``aria-label`` such as ``AU12`` or ``AU12L``); Vuetify's own slider
thumb carries no accessible name.
"""

from __future__ import annotations

from facer.studio.model import StudioModel

__all__ = ["build_layout", "state_key", "PLANE_PX"]

#: Side of the emotion plane element in CSS pixels.
PLANE_PX = 260


def state_key(key: str) -> str:
    """The trame state name of an AU slider key (``AU12L -> au_AU12L``)."""
    return f"au_{key}"


def _attr(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;")


def _range(html, name: str, state: str, lo: float, hi: float, step: float, width: str = "",
           extra: tuple[str, ...] = ()) -> None:
    size = f"width: {width}" if width else "flex: 1 1 0; min-width: 0"
    html.Input(type="range", min=lo, max=hi, step=step, style=size,
               raw_attrs=[f'aria-label="{_attr(name)}"', f'v-model.number="{state}"', *extra])


def _au_row(html, key: str, label: str, title: str, split: str | None = None,
            base: str = "") -> None:
    """One slider row: key, range, "0.75 D"; with ``split`` (a state name) the L/R toggle."""
    with html.Div(classes="d-flex align-center", style="gap: 6px; height: 26px", title=title):
        html.Span(label, style="width: 52px; font-family: monospace")
        _range(html, key, state_key(key), 0, 1, 0.01)
        html.Span(f"{{{{ au_text['{key}'] }}}}", style="width: 56px; text-align: right; "
                  "font-family: monospace; white-space: nowrap")
        with html.Label(style="width: 44px; font-size: 11px; white-space: nowrap"):
            if split:
                html.Input(type="checkbox", raw_attrs=[f'aria-label="split {base} left/right"',
                                                       f'v-model="{split}"'])
                html.Span("L/R")


def build_layout(server, model: StudioModel, title: str = "facer studio"):
    """The page of ``model`` on ``server`` (a trame server, vue3 client)."""
    from trame.ui.vuetify3 import SinglePageLayout
    from trame.widgets import html
    from trame.widgets import vuetify3 as v3

    with SinglePageLayout(server, full_height=True) as layout:
        layout.title.set_text(title)
        layout.icon.hide()
        with layout.toolbar:
            v3.VSpacer()
            html.Span("{{ status }}", style="font-family: monospace; font-size: 12px",
                      raw_attrs=['aria-label="render time"', 'role="status"'])
        layout.footer.hide()
        with layout.content:
            with v3.VContainer(fluid=True, classes="pa-2"):
                with v3.VRow(dense=True):
                    with v3.VCol(cols=3, style="max-height: calc(100vh - 80px); overflow-y: auto"):
                        _au_panel(html, v3, model)
                    with v3.VCol(cols=5):
                        _face_column(html, v3)
                    with v3.VCol(cols=4, style="max-height: calc(100vh - 80px); overflow-y: auto"):
                        _plane_card(html, v3)
                        _preset_card(html, v3)
                        _clip_card(html, v3, model)
    return layout


def _au_panel(html, v3, model: StudioModel) -> None:
    groups = model.groups()
    with v3.VExpansionPanels(multiple=True, v_model=("open_regions", list(range(len(groups)))),
                             variant="accordion"):
        for region, sliders in groups.items():
            with v3.VExpansionPanel():
                v3.VExpansionPanelTitle(region, raw_attrs=[f'aria-label="{region}"'])
                with v3.VExpansionPanelText():
                    for s in sliders:
                        title = f"{s.key} {s.name}"
                        if not s.sides:
                            _au_row(html, s.key, s.key, title)
                            continue
                        if not s.bilateral:  # only halves in this face's map: always apart
                            for half in s.sides:
                                _au_row(html, half, half, title)
                            continue
                        split = f"split_{s.key}"
                        with html.Div(v_if=f"!{split}"):
                            _au_row(html, s.key, s.key, title, split, s.key)
                        with html.Div(v_if=split):
                            for half in s.sides:
                                side = "left" if half.endswith("L") else "right"
                                _au_row(html, half, half, f"{title} ({side})",
                                        split if side == "left" else None, s.key)


def _face_column(html, v3) -> None:
    with v3.VCard(classes="pa-2"):
        html.Img(src=("image", ""), alt="face", style="width: 100%; display: block; "
                 "touch-action: none; cursor: grab; user-select: none",
                 raw_attrs=['draggable="false"',
                            '@pointermove="$event.buttons === 1 && '
                            "trigger('orbit', [$event.movementX, $event.movementY])\""])
        _view_group(html, v3)
        v3.VTextField(label="FACS code", v_model=("code", "0"), density="compact",
                      classes="mt-3", hide_details=True, spellcheck="false",
                      style="font-family: monospace")
        html.Pre("{{ code_error }}", v_show="code_error", classes="text-error mt-1",
                 style="white-space: pre; font-size: 13px; overflow-x: auto",
                 raw_attrs=['role="alert"', 'aria-label="code error"'])


def _view_group(html, v3) -> None:
    """View & light: the camera (preset, azimuth, elevation: the scene's own direction) and
    the scales of the camera distance and the key light (render DOFs, 1: as the pose or clip
    says); the server's account of what the picture was drawn with below them."""
    with html.Div(classes="mt-2", raw_attrs=['role="group"', 'aria-label="view and light"']):
        with html.Div(classes="d-flex align-center", style="gap: 8px"):
            v3.VSelect(label="camera", items=("cameras", []), v_model=("camera", "front"),
                       density="compact", hide_details=True, style="max-width: 180px")
            html.Span("azimuth", style="font-size: 12px")
            _range(html, "azimuth", "azimuth", -180, 180, 1, "30%")
            html.Span("elevation", style="font-size: 12px")
            _range(html, "elevation", "elevation", -80, 80, 1, "20%")
        with html.Div(classes="d-flex align-center mt-1", style="gap: 8px; font-size: 12px"):
            html.Span("distance")
            _range(html, "distance", "distance", 0.5, 3, 0.05)
            html.Span("{{ distance.toFixed(2) }}", style="width: 32px; font-family: monospace")
            html.Span("key light")
            _range(html, "key light", "key_light", 0, 3, 0.05)
            html.Span("{{ key_light.toFixed(2) }}", style="width: 32px; font-family: monospace")
        html.Div("{{ view_text }}", style="font-size: 11px; font-family: monospace",
                 classes="text-medium-emphasis", raw_attrs=['role="status"', 'aria-label="view"'])


def _plane_card(html, v3) -> None:
    half = PLANE_PX / 2
    with v3.VCard(classes="pa-2 mb-2"):
        v3.VCardSubtitle("emotion plane (valence →, arousal ↑)", classes="px-0")
        with html.Div(classes="d-flex", style="gap: 8px"):
            # the pointer's offset in the plane and the plane's size, in CSS pixels
            rect = "$event.currentTarget.getBoundingClientRect()"
            pick = (f"trigger('plane_pick', [$event.clientX - {rect}.left, "
                    f"$event.clientY - {rect}.top, {rect}.width, {rect}.height])")
            with html.Div(
                    style=(f"position: relative; width: {PLANE_PX}px; height: {PLANE_PX}px; "
                           "flex: none; background: #23262b; border-radius: 4px; "
                           "touch-action: none; cursor: crosshair; outline-offset: 2px"),
                    raw_attrs=['role="application"', 'aria-label="emotion plane"',
                               'tabindex="0"',
                               f'@pointerdown="{_attr(pick)}"',
                               f'@pointermove="$event.buttons === 1 && ({_attr(pick)})"',
                               "@keydown.prevent=\"trigger('plane_key', [$event.key])\""]):
                html.Div(style=f"position: absolute; left: {half}px; top: 0; bottom: 0; "
                         "border-left: 1px solid #555; pointer-events: none")
                html.Div(style=f"position: absolute; top: {half}px; left: 0; right: 0; "
                         "border-top: 1px solid #555; pointer-events: none")
                with html.Div(v_for="p in plane_points", key="p.name",
                              raw_attrs=[':style="{position: \'absolute\', left: ((p.v + 1) * '
                                         f'{half} - 4) + \'px\', top: ((1 - p.a) * {half} - 4)'
                                         ' + \'px\', pointerEvents: \'none\'}"']):
                    html.Div(style="width: 8px; height: 8px; border-radius: 4px; "
                             "background: #8fc1ff")
                    html.Span("{{ p.name }}", style="position: absolute; left: 10px; top: -5px; "
                              "font-size: 10px; color: #cfd8e3; white-space: nowrap")
                html.Div(v_if="plane_mark",
                         raw_attrs=[':style="{position: \'absolute\', left: ((plane_mark[0] + 1)'
                                    f' * {half} - 7) + \'px\', top: ((1 - plane_mark[1]) * {half}'
                                    ' - 7) + \'px\', width: \'14px\', height: \'14px\', '
                                    'border: \'2px solid #ffb454\', borderRadius: \'7px\', '
                                    'pointerEvents: \'none\'}"'])
            with html.Div(style="font-size: 12px; min-width: 0"):
                v3.VSelect(label="blend method", items=("methods", []),
                           v_model=("method", "polar"), density="compact", hide_details=True)
                html.Div("{{ plane_text }}", classes="mt-2", style="font-family: monospace",
                         raw_attrs=['aria-label="point"'])
                html.Div("weights", classes="mt-1 text-medium-emphasis")
                with html.Ul(style="list-style: none; padding: 0",
                             raw_attrs=['aria-label="preset weights"']):
                    html.Li("{{ w[0] }} {{ w[1] }}", v_for="w in plane_weights", key="w[0]",
                            style="font-family: monospace")


def _preset_card(html, v3) -> None:
    with v3.VCard(classes="pa-2 mb-2"):
        v3.VCardSubtitle("presets", classes="px-0")
        with html.Div(classes="d-flex", style="gap: 8px"):
            v3.VSelect(label="preset", items=("preset_names", []), v_model=("preset", None),
                       density="compact", hide_details=True)
            v3.VSelect(label="variant", items=("variant_names", []), v_model=("variant", None),
                       density="compact", hide_details=True, clearable=True,
                       disabled=("variant_names.length === 0",))
        v3.VTextField(label="preset name", v_model=("preset_name", ""), density="compact",
                      hide_details=True, classes="mt-2")
        with html.Div(classes="d-flex mt-2", style="gap: 8px"):
            v3.VTextField(label="valence", v_model=("valence", "0"), density="compact",
                          hide_details=True)
            v3.VTextField(label="arousal", v_model=("arousal", "0"), density="compact",
                          hide_details=True)
        v3.VTextField(label="source", v_model=("preset_source", ""), density="compact",
                      hide_details=True, classes="mt-2")
        v3.VTextField(label="description", v_model=("preset_description", ""),
                      density="compact", hide_details=True, classes="mt-2")
        v3.VBtn("save preset",
                click=("trigger('save_preset', [preset_name, valence, arousal, preset_source, "
                       "preset_description])"), classes="mt-2", color="primary",
                variant="tonal")
        html.Pre("{{ preset_error }}", v_show="preset_error", classes="text-error mt-1",
                 style="white-space: pre-wrap; font-size: 12px",
                 raw_attrs=['role="alert"', 'aria-label="preset error"'])
        html.Div("{{ preset_message }}", v_show="preset_message", classes="mt-1",
                 style="font-size: 12px", raw_attrs=['role="status"',
                                                     'aria-label="preset message"'])


def _clip_card(html, v3, model: StudioModel) -> None:
    with v3.VCard(classes="pa-2"):
        v3.VCardSubtitle("clips", classes="px-0")
        with html.Div(classes="d-flex align-center", style="gap: 8px"):
            v3.VTextField(label="clip file", v_model=("clip_path", ""), density="compact",
                          hide_details=True, placeholder="clips/smile.toml")
            v3.VBtn("open clip", click="trigger('open_clip', [clip_path])", variant="tonal")
        if model.animations:
            v3.VSelect(label="face animation", items=("animation_names", []),
                       v_model=("animation", None), density="compact", hide_details=True,
                       classes="mt-2")
        html.Pre("{{ clip_error }}", v_show="clip_error", classes="text-error mt-1",
                 style="white-space: pre-wrap; font-size: 12px",
                 raw_attrs=['role="alert"', 'aria-label="clip error"'])
        with html.Div(v_show="clip_frames > 0"):
            html.Div("{{ clip_info }}", style="font-size: 12px", classes="mt-1")
            with html.Div(classes="d-flex align-center", style="gap: 8px"):
                v3.VBtn("{{ clip_playing ? 'pause' : 'play' }}", click="trigger('play')",
                        density="compact", variant="tonal", style="min-width: 64px")
                html.Input(type="range", min=0, step=1,
                           style="flex: 1",
                           raw_attrs=['aria-label="clip frame"',
                                      'v-model.number="clip_frame"',
                                      ':max="Math.max(clip_frames - 1, 0)"'])
                html.Span("{{ clip_frame }}", style="width: 40px; font-family: monospace")
            with html.Div(classes="d-flex align-center mt-2", style="gap: 8px"):
                v3.VTextField(label="video file", v_model=("video_path", ""), density="compact",
                              hide_details=True)
                v3.VBtn("render video", click="trigger('render_video', [video_path])", variant="tonal",
                        disabled=("video_busy",))
            v3.VProgressLinear(model_value=("video_progress", 0), height=6, classes="mt-2",
                               raw_attrs=['aria-label="video progress"'])
            html.Div("{{ video_message }}", style="font-size: 12px; word-break: break-all",
                     raw_attrs=['role="status"', 'aria-label="video message"'])
