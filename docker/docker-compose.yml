# The full skylane topology: a server, the MARL-SA learner (networked), the drone replicas (search
# module, then the learner's frozen DQN copies), and the Python example agent in a second room.
# A demo that ends by itself:
#   podman-compose -f docker/docker-compose.yml up --exit-code-from learner   (or docker compose)
# trains MARL-SA on near-grid9 for 3 x 2,000 episodes; when the learner is done, docker/learn.sh
# draws the curves and exits, `up` stops the topology and returns the learner's status (0). The
# `results` volume then holds curves.png (goal rate and team cost against episodes), marl-sa.csv
# (one row per training episode), marl-sa.weights (the trained network) and summary.json (greedy
# evaluation on 1,000 held-back tasks, with cost_ratio to optimal), plus the optimal solver's cache.
# The fleet: `drone` has SKYLANE_DRONE_REPLICAS replicas (default 2), each claiming one free drone
# of room marl, which docker/serve.sh sizes to 1 + SKYLANE_DRONE_REPLICAS; podman-compose 1.0.x
# ignores `--scale` (it reads deploy.replicas only), so scale with the variable:
#   SKYLANE_DRONE_REPLICAS=4 podman-compose -f docker/docker-compose.yml up --exit-code-from learner
# (docker compose: the same variable, or --scale drone=N with SKYLANE_DRONE_REPLICAS=N.)
# Run for real by scripts/container-demo.sh; checked in ctest by tests/compose/check_compose.py.
version: "3.8"

x-skylane: &skylane
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: skylane:latest
  environment:
    SKYLANE_MAPS_DIR: /opt/skylane/maps
    SKYLANE_DRONE_REPLICAS: "${SKYLANE_DRONE_REPLICAS:-2}"

services:
  server:
    <<: *skylane
    # --log-level warn: the demo's output is the learner's (at info the server logs joins, claims,
    # policy relays and a summary of its rooms' episodes every 5 s)
    command: ["sh", "/opt/skylane/docker/serve.sh",
              "skylane-server", "--host", "0.0.0.0", "--port", "7415",
              "--config", "/opt/skylane/docker/demo-rooms.json",
              "--maps-dir", "/opt/skylane/maps",
              "--http-host", "0.0.0.0", "--http-port", "7416", "--log-level", "warn"]
    ports:
      - "7415:7415"
      - "7416:7416"

  learner:
    <<: *skylane
    depends_on: [server]
    command: ["sh", "/opt/skylane/docker/learn.sh",
              "skylane-learner", "--map", "/opt/skylane/maps/near-grid9.json", "--drones", "3",
              "--rounds", "3", "--episodes-per-round", "2000", "--seed", "1",
              "--method", "marl-sa", "--server", "server:7415", "--room", "marl",
              "--out", "/results"]
    volumes:
      - results:/results

  python-agent:
    <<: *skylane
    depends_on: [server]
    # --episodes 0: flies until the topology stops, so the learner is the first service to exit
    command: ["python3", "/opt/skylane/client/python/example_agent.py", "--host", "server",
              "--port", "7415", "--room", "python", "--drones", "2", "--episodes", "0",
              "--wait", "60"]

  drone:
    <<: *skylane
    # after the learner, which claims drone 0 (a replica claims the lowest free drone)
    depends_on: [server, learner]
    deploy:
      replicas: ${SKYLANE_DRONE_REPLICAS:-2}
    command: ["skylane-drone", "--host", "server", "--port", "7415", "--room", "marl",
              "--drones", "1", "--wait", "60"]

volumes:
  results:
