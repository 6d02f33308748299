//! `quadfmu`: the command line (the library `cli` holds the commands).

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(cli::main_from(std::env::args_os()))
}
