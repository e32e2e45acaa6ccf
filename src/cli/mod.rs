//! The command line: one module per command (or family of commands), shared arguments in
//! [`args`]. Each command parses, calls the library, prints, and gives the exit status.

mod args;
mod eval;
mod extract;
mod pictures;
mod tracks;

pub(crate) use args::*;
pub(crate) use eval::*;
pub(crate) use extract::*;
pub(crate) use pictures::*;
pub(crate) use tracks::*;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "probecut",
    version,
    about = "Median-cut point lights for HDR light-probe sequences, stable over time",
    after_help = "Examples:\n  probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json\n  probecut extract shot/ --frames 1001-1100 --lights 128 --format csv -o lights.csv\n  probecut extract probe.hdr --max-error 1% -o lights.json\n  probecut extract 'shot/probe.####.exr' --track --format usda -o lights.usda\n  probecut eval probe.exr --lights 4,16,64,256,1024 -o eval/\n  probecut preview probe.exr --lights 64 -o preview.png\n  probecut render probe.exr --lights 16,64,256 -o render.png"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Cut every frame of a lat-long HDR sequence into N lights (coherently over a sequence)
    #[command(after_help = "Examples:\n  \
        probecut extract 'shot/probe.####.exr' --lights 64 -o lights.json   # coherent: a sequence's default\n  \
        probecut extract 'shot/probe.%04d.exr' --frames 1001-1100:2 -o lights.json\n  \
        probecut extract shot/ --frames 1001-1100 --lights 128 --format csv -o lights.csv\n  \
        probecut extract probe.hdr --lights 16            # one frame is a sequence of one\n  \
        probecut extract a.exr b.exr c.exr --layer diffuse --threads 2 -o lights.json\n  \
        probecut extract 'shot/probe.####.exr' --track -o tracks.json   # stable over time, with track ids\n  \
        probecut extract 'shot/probe.####.exr' --independent -o lights.json   # every frame on its own\n  \
        probecut extract probe.exr --max-error 1% --max-lights 256 -o lights.json\n  \
        probecut extract 'shot/probe.####.exr' --max-error 1% -o lights.json   # fewest lights, no popping\n  \
        probecut extract probe.exr --refine 10 -o lights.json   # Lloyd refinement\n  \
        probecut extract 'shot/probe.####.exr' --track --format usda -o lights.usda\n\n\
        Frames that cannot be read are listed under \"failed\" in the output and on stderr;\n\
        the others are still written, and the exit status is 1.")]
    Extract(ExtractArgs),
    /// Give every light a track id: consecutive frames matched by optimal assignment
    #[command(after_help = "Examples:\n  \
        probecut track lights.json -o tracks.json\n  \
        probecut track lights.json --gate 10 --energy-weight 0.5 -o tracks.json")]
    Track(TrackArgs),
    /// Measure jitter and flicker of a tracked sequence: report.json + report.html
    #[command(after_help = "Examples:\n  \
        probecut report tracks.json -o report/\n  \
        probecut report tracks.json --frames 'shot/probe.####.exr' -o report/   # adds the exact comparisons")]
    Report(ReportArgs),
    /// Smooth lights along their tracks. With --frames: directions smoothed along the
    /// lights matched within twice the tracking gate seed each frame's lights, whose
    /// energy and position come from that frame (one Lloyd step); the result is tracked
    /// afresh. Without: only the file's own lights are blended, which lowers jitter but
    /// cannot promise anything against the true lighting
    #[command(after_help = "Examples:\n  \
        probecut smooth tracks.json --frames 'shot/probe.####.exr' -o smooth.json   # recommended; prints before/after\n  \
        probecut smooth tracks.json -o smooth.json   # no frames: blends the lights only")]
    Smooth(SmoothArgs),
    /// Compare a report with a baseline report and limits: exit 0 ok, 1 worse, 2 unusable
    #[command(after_help = "Examples:\n  \
        probecut check report/report.json --baseline baseline.json --tolerance 5%\n  \
        probecut check report/report.json --max-jitter 1.0 --max-glossy-tv 1.5")]
    Check(CheckArgs),
    /// Join lights files of disjoint frame ranges (cut on several machines) into one
    #[command(after_help = "Example:\n  probecut merge part1.json part2.json -o all.json")]
    Merge(MergeArgs),
    /// Speed against error: every method and count timed and compared with exact integration
    #[command(after_help = "Examples:\n  \
        probecut eval probe.exr --lights 4,16,64,256,1024 -o eval/\n  \
        probecut eval a.exr b.hdr --methods median-centroid,variance --lights 64 -o eval/\n  \
        probecut eval 'shot/probe.####.exr' --frames 1001-1010:5 -o eval/\n\n\
        Writes eval.md (tables), eval.csv (every number) and eval.svg (diffuse error\n\
        against time, log-log). Times are medians on one thread, decode shown apart.")]
    Eval(EvalArgs),
    /// Draw a frame with its regions and lights (the paper's Fig. 1) as PNG
    #[command(after_help = "Examples:\n  \
        probecut preview probe.exr --lights 64 -o preview.png\n  \
        probecut preview 'shot/probe.####.exr' --lights 64 -o previews/   # one PNG per frame\n  \
        probecut preview 'shot/probe.####.exr' --tracks tracks.json -o previews/   # coloured by track\n\n\
        A disc's area is its light's share of the frame's energy (x 1/20 of the picture).")]
    Preview(PreviewArgs),
    /// Light a sphere with 16, 64, 256 lights beside the exact answer (the paper's Fig. 2)
    #[command(after_help = "Examples:\n  \
        probecut render probe.exr --lights 16,64,256 -o render.png\n  \
        probecut render 'shot/probe.####.exr' --frames 1001-1010 -o renders/   # one PNG per frame\n\n\
        Rows: diffuse sphere, its difference from exact, glossy sphere (Phong 32), its\n\
        difference; the RMS error is printed under each difference panel.")]
    Render(RenderArgs),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("probecut").chain(args.iter().copied()))
    }

    fn extract(args: &[&str]) -> ExtractArgs {
        match parse(&[&["extract"], args].concat()).map(|c| c.command) {
            Ok(Command::Extract(a)) => a,
            Ok(_) => panic!("not extract"),
            Err(e) => panic!("{e}"),
        }
    }

    /// The library's enums are the option values, by their lights-file names, with the
    /// defaults the README states.
    #[test]
    fn options_take_the_librarys_values() {
        let a = extract(&["p.exr"]);
        assert_eq!((a.split, a.place), (Split::Variance, Placement::Centroid));
        assert_eq!(a.nonfinite, NonFinite::Error);
        assert_eq!((a.lights, a.read.mapping), (64, None));
        let a = extract(&[
            "p.exr",
            "--split",
            "median",
            "--place",
            "center",
            "--nonfinite",
            "zero",
            "--mapping",
            "mirrorball",
            "-n",
            "16",
            "--frames",
            "1-3",
        ]);
        assert_eq!(
            (a.split, a.place, a.nonfinite),
            (Split::Median, Placement::Center, NonFinite::Zero)
        );
        assert_eq!((a.read.mapping, a.lights), (Some(Mapping::Mirrorball), 16));
        assert_eq!(a.input.frames.as_deref(), Some("1-3"));
        for m in [Mapping::Latlong, Mapping::Angular, Mapping::Mirrorball] {
            assert_eq!(
                extract(&["p.exr", "--mapping", m.name()]).read.mapping,
                Some(m)
            );
        }
    }

    /// Values out of range are refused while parsing, naming the option.
    #[test]
    fn bad_values_are_refused_by_name() {
        for (args, flag) in [
            (&["-n", "0"][..], "--lights"),
            (&["--threads", "0"], "--threads"),
            (&["--refine", "-1"], "--refine"),
            (&["--split", "mean"], "--split"),
            (&["--gate", "200"], "--gate"),
            (&["--max-pixels", "0"], "--max-pixels"),
            (&["--radius", "x"], "--radius"),
        ] {
            let e = parse(&[&["extract", "p.exr"], args].concat())
                .err()
                .unwrap_or_else(|| panic!("{args:?} parsed"))
                .to_string();
            assert!(e.contains(flag), "{args:?}: {e}");
        }
    }

    /// Every command that reads frames takes the same inputs and `--frames`, and every
    /// command takes `-q`.
    #[test]
    fn shared_flags_are_the_same_everywhere() {
        for command in ["extract", "eval", "preview", "render"] {
            assert!(
                parse(&[command, "p.####.exr", "--frames", "1-2", "-q"]).is_ok(),
                "{command}"
            );
            assert!(
                parse(&[command, "--frames", "1-2"]).is_err(),
                "{command} without inputs"
            );
        }
        for args in [
            &["track", "t.json", "-q"][..],
            &["report", "t.json", "-q"],
            &["smooth", "t.json", "-q"],
            &["check", "r.json", "--max-jitter", "1", "-q"],
            &["merge", "a.json", "b.json", "-q"],
        ] {
            assert!(parse(args).is_ok(), "{args:?}");
        }
    }
}
