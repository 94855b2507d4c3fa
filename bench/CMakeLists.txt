# Google Benchmark binaries (one per hot kernel); run them from build/release/bin.
