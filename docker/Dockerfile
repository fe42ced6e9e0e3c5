# skylane: multi-stage image. The build stage uses the same set-up script as the README, so the two
# cannot drift; the runtime stage has only runtime libraries, build/bin/, maps and the Python client.
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN rm -rf build && BUILD_DIR=build bash scripts/build.sh -DSKYLANE_BUILD_TESTS=OFF -DSKYLANE_BUILD_BENCHMARKS=OFF

FROM debian:bookworm-slim AS runtime
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libprotobuf32 libspdlog1.10 libfmt9 libstdc++6 python3 python3-protobuf python3-matplotlib \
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
USER skylane
EXPOSE 7415
CMD ["skylane-server", "--host", "0.0.0.0", "--port", "7415"]
