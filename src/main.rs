fn main() {
    println!("trilab {}", env!("CARGO_PKG_VERSION"));
}
