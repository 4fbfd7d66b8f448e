"""The sound of a run analysed by a standard tool: Praat (through praat-parselmouth).

Writes each run's mouth pressure as a WAV file (``Result.to_wav``: the second half of the run,
44.1 kHz), then lets Praat measure its pitch (``To Pitch``, autocorrelation) and its
formants (``To Formant (burg)``: 5 formants up to 5000 Hz, 25 ms windows), and puts
them beside voxrs's own metrics (f0 from the glottal cycles, the PSD peaks of p_m) and
the tract's modal formants. Results: ``benchmarks/results/sound_analysis.json``; the
WAV files beside them.

    pip install praat-parselmouth
    python benchmarks/studies/sound_analysis.py RUN [RUN ...]   # run dirs, .h5 or .npz
"""

import argparse
import json
import os
import sys

import numpy as np
import voxrs

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RESULTS = os.path.join(ROOT, "benchmarks", "results")


def praat(path):
    import parselmouth

    snd = parselmouth.Sound(path)
    # Praat needs three periods of the pitch floor in the sound: 75 Hz, or higher for
    # a short sound.
    floor = max(75.0, 3.05 / snd.get_total_duration())
    pitch = snd.to_pitch(time_step=0.01, pitch_floor=floor, pitch_ceiling=600.0)
    f0 = pitch.selected_array["frequency"]
    voiced = f0[f0 > 0]
    formant = snd.to_formant_burg(
        time_step=0.01, max_number_of_formants=5, maximum_formant=5000.0, window_length=0.025
    )
    times = [
        formant.get_time_from_frame_number(k + 1) for k in range(formant.get_number_of_frames())
    ]
    out = {
        "duration_s": snd.get_total_duration(),
        "f0_median_hz": float(np.median(voiced)) if voiced.size else None,
        "voiced_fraction": float(voiced.size / max(f0.size, 1)),
    }
    for n in (1, 2, 3):
        vals = np.array([formant.get_value_at_time(n, t) for t in times], dtype=float)
        vals = vals[np.isfinite(vals)]
        out[f"F{n}_median_hz"] = float(np.median(vals)) if vals.size else None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--names", nargs="*", default=None)
    ap.add_argument("--out", default=os.path.join(RESULTS, "sound_analysis.json"))
    args = ap.parse_args()
    case = voxrs.load_case(os.path.join(ROOT, "cases", "vowel_i.toml"))
    report = {"tract_formants_hz": case.formants(3), "runs": {}}
    for k, path in enumerate(args.runs):
        name = args.names[k] if args.names else os.path.splitext(os.path.basename(path))[0]
        res = voxrs.open_result(path)
        wav = os.path.join(RESULTS, f"sound_{name}.wav")
        info = res.to_wav(wav, settled=False)  # the second half of the run: 0.1 s of 0.2
        try:
            m = res.metrics()
            ours = {"f0_hz": m["f0_hz"], "psd_peaks_hz": m["psd_peaks_hz"]}
        except voxrs.analysis.AnalysisInputError as e:
            ours = {"error": str(e)}
        report["runs"][name] = {
            "source": os.path.relpath(path, ROOT),
            "wav": os.path.relpath(wav, ROOT),
            "wav_from_s": info["from_s"],
            "wav_duration_s": info["duration_s"],
            "praat": praat(wav),
            "voxrs": ours,
        }
        print(name, json.dumps(report["runs"][name], default=float), file=sys.stderr)
    with open(args.out, "w") as f:
        json.dump(report, f, indent=1, default=float)
    print(json.dumps(report, indent=1, default=float))


if __name__ == "__main__":
    main()
