find_package(benchmark REQUIRED)
add_executable(bench_integrators bench_integrators.cpp)
target_link_libraries(bench_integrators PRIVATE aerom::integrators benchmark::benchmark aerom_warnings)
target_compile_definitions(bench_integrators PRIVATE AEROM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
