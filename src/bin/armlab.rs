//! The `armlab` command line with the built-in laws ([`armlab::cli`]).

fn main() -> std::process::ExitCode {
    armlab::cli::main()
}
