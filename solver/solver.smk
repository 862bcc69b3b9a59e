from glob import glob

# Snakemake deletes build/dem before this job runs, so a rebuild always relinks it and its
# time stamp moves past every source.
rule build_solver:
    input:
        sorted(glob("solver/**/*.hpp", recursive=True) + glob("solver/**/*.cpp", recursive=True)),
        sorted(glob("cmake/*.cmake")),
        "CMakeLists.txt",
    output:
        "build/dem",
    threads: 2
    log:
        "logs/build_solver.log",
    conda:
        "../envs/build.yaml"
    shell:
        "cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > {log} 2>&1"
        " && cmake --build build --target dem -j{threads} >> {log} 2>&1"
