# skylane: multi-stage image. The build stage uses the README's set-up script (its --minimal set:
# what a test-free build needs, no Chromium, PyTorch or clang), so the two cannot drift; the runtime
# stage has only runtime libraries, build/bin/, maps, the Python client and the plot script.
# Built and run for real with podman: scripts/container-demo.sh (docs/OPERATIONS.md).
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN bash scripts/setup.sh --minimal && rm -rf /var/lib/apt/lists/*
COPY . .
RUN rm -rf build && BUILD_DIR=build bash scripts/build.sh -DSKYLANE_BUILD_TESTS=OFF -DSKYLANE_BUILD_BENCHMARKS=OFF

FROM debian:bookworm-slim AS runtime
# python3-matplotlib: docker/learn.sh draws curves.png from the learner's CSV
# (tools/plot/plot_run.py). python3-munkres satisfies python3-fonttools' "python3-scipy |
# python3-munkres", which apt otherwise meets with SciPy, which brings Pythran, g++ and Boost
# (this layer measured at 1.31 GB with SciPy, 0.56 GB with munkres).
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libprotobuf32 libspdlog1.10 libfmt9 libstdc++6 python3 python3-protobuf python3-numpy \
      python3-matplotlib python3-munkres \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --create-home --uid 10001 skylane \
 && mkdir -p /results && chown skylane:skylane /results
WORKDIR /opt/skylane
COPY --from=build /src/build/bin/ /opt/skylane/build/bin/
COPY --from=build /src/build/python/ /opt/skylane/build/python/
COPY maps/ /opt/skylane/maps/
COPY client/python/ /opt/skylane/client/python/
COPY tools/ /opt/skylane/tools/
COPY docker/ /opt/skylane/docker/
ENV SKYLANE_MAPS_DIR=/opt/skylane/maps
ENV PATH=/opt/skylane/build/bin:$PATH
ENV MPLCONFIGDIR=/tmp/matplotlib
USER skylane
EXPOSE 7415 7416
CMD ["skylane-server", "--host", "0.0.0.0", "--port", "7415"]
