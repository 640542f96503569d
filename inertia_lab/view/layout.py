"""The Foxglove layout of the lab (``config/foxglove_layout.json``): what an engineer watches
during a campaign, one panel per question.

* the drive sprocket's ω from the RS-38 encoder (rad/s);
* the running ε of the current drop (rad/s², velocity and position fits) with its fit
  statistics (r², Eq. 24; c_cor, Eq. 23);
* I_echiv per run (Eq. 22) beside the whole-run joint fit (kg·m²);
* the pendulum's gyro rate about the suspension axis (rad/s) and the detected period (s);
* δ per gear (Eq. 37).

Every path names a topic the view serves: a lab topic's own fields, or an estimate's typed
channel (:func:`~inertia_lab.view.bridge.typed_topic`).
"""

from __future__ import annotations

from inertia_lab.view.bridge import typed_topic

__all__ = ['GEARS', 'PLOTS', 'layout_json', 'plot_paths']

#: The gears δ is plotted for.
GEARS = ('I', 'II', 'III', 'IV')
_RUN, _JOINT = typed_topic('/estimates/gravitational/run'), \
    typed_topic('/estimates/gravitational/joint_fit')
_FIT, _DELTA = typed_topic('/estimates/gravitational/fit'), \
    typed_topic('/estimates/delta/gears')

#: Title → the (path, label) series of each Plot panel, top to bottom.
PLOTS: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    ('Drive sprocket ω (rad/s), RS-38 encoder',
     (('/drive_wheel/joint_states.velocity[0]', 'ω'),)),
    ('Running ε of the drop (rad/s²) and its fit',
     ((f'{_FIT}.eps_velocity_rad_s2', 'ε, velocity fit'),
      (f'{_FIT}.eps_position_rad_s2', 'ε, position fit'),
      (f'{_FIT}.r2', 'r² (Eq. 24)'), (f'{_FIT}.c_cor', 'c_cor (Eq. 23)'))),
    ('I_echiv per run (kg·m²): Eq. 22 and the joint fit',
     ((f'{_RUN}.i_echiv_kg_m2', 'I_echiv, Eq. 22'),
      (f'{_JOINT}.i_kg_m2', 'I, joint fit'))),
    ('Pendulum: gyro rate (rad/s) and period (s)',
     (('/pendulum/imu/data.angular_velocity.z', 'gyro z'),
      ('/estimates/pendulum/period.data', 'period'))),
    ('δ per gear (Eq. 37)',
     tuple((f'{_DELTA}.{g}.delta', f'δ gear {g}') for g in GEARS)),
)


def plot_paths() -> list[str]:
    """Every message path the layout plots."""
    return [path for _, series in PLOTS for path, _ in series]


def layout_json() -> str:
    """The layout as Foxglove's JSON (one line per file, newline-terminated)."""
    # here, not at the top: foxglove-sdk loads its Rust core, which only the view needs
    import foxglove.layouts as fl
    panels = [fl.SplitItem(content=fl.PlotPanel(
        title=title, config=fl.PlotConfig(paths=[
            fl.PlotSeries(value=path, label=label, timestamp_method='receiveTime')
            for path, label in series])))
        for title, series in PLOTS]
    left = fl.SplitContainer(direction='column', items=panels[:3])
    right = fl.SplitContainer(direction='column', items=panels[3:])
    layout = fl.Layout(content=fl.SplitContainer(
        direction='row', items=[fl.SplitItem(content=left), fl.SplitItem(content=right)]))
    return layout.to_json() + '\n'
