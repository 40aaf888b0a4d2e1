# schema/*.sql are embedded into storage/ at build time (see storage/CMakeLists.txt).
