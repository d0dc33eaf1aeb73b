"""Commands on data: stereo-eval (datasets), bag-info, decide and replay (recordings)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from bumperlab.cli.app import OutOpt, _guard, app
from bumperlab.errors import InputError
from bumperlab.text import printable


def _evaluate_dataset(dataset: str, methods, write_folder: Path | None) -> dict:
    from bumperlab.io.middlebury import MiddleburyPair, read_middlebury, write_middlebury
    from bumperlab.stereo import middlebury as mb

    if dataset == "motorcycle":
        if write_folder is not None:
            left, right, truth = mb.load_motorcycle()
            write_middlebury(write_folder, MiddleburyPair(
                left, right, truth, focal_px=mb.MOTORCYCLE_FOCAL_PX,
                baseline_m=mb.MOTORCYCLE_BASELINE_M, doffs=mb.MOTORCYCLE_DOFFS_PX,
                ndisp=mb.MOTORCYCLE_NDISP))
        return mb.evaluate_motorcycle(methods=methods)
    if write_folder is not None:
        raise InputError("--write-folder: only with --dataset motorcycle")
    pair = read_middlebury(dataset)
    return mb.evaluate_pair(pair.left, pair.right, pair.truth, focal_px=pair.focal_px,
                            baseline_m=pair.baseline_m, dataset=dataset, ndisp=pair.ndisp,
                            methods=methods)


@app.command("stereo-eval")
def stereo_eval(dataset: str = typer.Option(
                    "motorcycle", "--dataset", metavar="motorcycle|PATH",
                    help="'motorcycle' (shipped with scikit-image) or a Middlebury 2014 "
                         "folder: im0.png, im1.png, disp0GT.pfm, calib.txt."),
                as_json: bool = typer.Option(False, "--json", help="Print JSON."),
                methods: Optional[str] = typer.Option(None, "--methods",
                                                      help="Comma-separated subset."),
                write_folder: Optional[Path] = typer.Option(
                    None, "--write-folder", metavar="DIR",
                    help="Also write the Motorcycle pair as a Middlebury 2014 folder.")):
    """Every stereo method on a stereo pair with ground truth (Middlebury 2014 layout).\f

    Parameters
    ----------
    dataset : str
        ``--dataset``: ``motorcycle`` or a folder path.
    as_json : bool
        ``--json``: print JSON instead of a table.
    methods : str, optional
        ``--methods``: comma-separated method names (default: all).
    write_folder : Path, optional
        ``--write-folder``: where to write Motorcycle as a Middlebury folder.
    """
    chosen = methods.split(",") if methods else None
    res = _guard(_evaluate_dataset, dataset, chosen, write_folder)
    if as_json:
        typer.echo(json.dumps(res, indent=2))
    else:
        from rich.console import Console
        from rich.table import Table

        t = Table(title=f"stereo-eval: {dataset}")
        for col in ("method", "bad2", "density", "ms"):
            t.add_column(col)
        for name, m in res["methods"].items():
            t.add_row(name, f"{m['bad2']:.3f}", f"{m['density']:.3f}", f"{m['ms']:.1f}")
        Console().print(t)


BagArg = typer.Argument(..., help="A ROS 1 .bag, or a ROS 2 bag folder (sqlite3 or MCAP).",
                        show_default=False, metavar="BAG")
RecordingOpt = typer.Option(..., "--config", help="The recording's sensors, mounts and "
                            "vehicle (RECORDING.yaml, version 1).", metavar="RECORDING.yaml")


@app.command("bag-info")
def bag_info(bag: Path = BagArg,
             as_json: bool = typer.Option(False, "--json", help="Print JSON.")):
    """A bag's topics: message types, counts and rates.\f

    ``bag`` as :data:`BagArg`; ``as_json``: ``--json``
    (:func:`bumperlab.io.bags.bag_info`'s document).
    """
    from bumperlab.io.bags import bag_info as info

    res = _guard(info, bag)
    if as_json:
        typer.echo(json.dumps(res, indent=2))
        return
    typer.echo(f"{printable(str(bag))}: {res['format']}, {res['messages']} messages, "
               f"{res['duration_s']:.3f} s")
    for topic, t in res["topics"].items():
        rate = "-" if t["rate_hz"] is None else f"{t['rate_hz']:.2f} Hz"
        typer.echo(f"  {printable(topic)}  {t['type']}  {t['count']}  {rate}")


@app.command()
def decide(cloud: Path = typer.Argument(..., help="A .pcd, .ply or .npy point cloud in the "
                                        "first sensor's frame.", show_default=False,
                                        metavar="CLOUD"),
           config: Path = RecordingOpt,
           as_json: bool = typer.Option(False, "--json", help="Print JSON.")):
    """The bumper's decision (stop, slow, clear) for one point-cloud file.\f

    ``cloud``, ``config`` and ``as_json`` as their help says
    (:func:`bumperlab.replay.decide_cloud`).
    """
    from bumperlab.replay import decide_cloud

    res = _guard(decide_cloud, cloud, config)
    if as_json:
        typer.echo(json.dumps(res, indent=2))
    else:
        near = res["nearest_obstacle_m"]
        typer.echo(f"{res['decision'].upper()} ({res['points']} points"
                   + ("" if near is None else f", nearest obstacle {near:.2f} m")
                   + f"): {printable(res['reason'])}")


@app.command()
def replay(bag: Path = BagArg, config: Path = RecordingOpt, out: Path = OutOpt):
    """Run the bumper on a recording frame by frame; writes replay.json.\f

    ``bag``, ``config`` and ``out`` as their help says
    (:func:`bumperlab.replay.replay`).
    """
    from bumperlab.io.outdir import check_out_dir
    from bumperlab.replay import replay as run_replay

    _guard(check_out_dir, out)
    doc = _guard(run_replay, bag, config, out)
    typer.echo(f"replayed {len(doc['frames'])} frames of {printable(str(bag))} → "
               f"{printable(str(out))}/replay.json", err=True)
