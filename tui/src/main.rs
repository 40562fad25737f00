//! `lsc`: the terminal client of the LSC daemon. Attaching, replay and control arrive with the
//! daemon-services and client issues; until then this binary prints its usage.

const USAGE: &str = "\
lsc — terminal client for the LSC simulation daemon (lscd)

usage (planned; see README):
  lsc                      attach to the only running daemon, or choose one
  lsc attach N             attach to daemon N
  lsc replay FILE.mcap     replay a recording with the same views
  lsc list                 list running daemons
  lsc ctl N <command>      control daemon N (status, pause, resume, step K, set wall-velocity V, checkpoint, stop)

This build has no live services yet: run simulations headless with `lscd run` (see `lscd --help`).
";

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    print!("{USAGE}");
    if args.is_empty() || args.iter().any(|a| a == "--help" || a == "-h") {
        std::process::ExitCode::SUCCESS
    } else {
        eprintln!("lsc: `{}` is not available in this build", args.join(" "));
        std::process::ExitCode::from(2)
    }
}
