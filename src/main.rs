fn main() {
    std::process::exit(slidegrasp::cli::run(std::env::args_os()));
}
