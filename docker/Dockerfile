# A cell image on Debian 12. It installs exactly what the bootstrap installs (bootstrap.sh is
# the one list of system and Python packages), then runs the demo by default.
#   docker build -f docker/Dockerfile -t pointing-cell .
#   docker run --rm pointing-cell            # make demo
#   docker run --rm pointing-cell make test
FROM debian:bookworm
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        make ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /cell
COPY . .
RUN ./bootstrap.sh
CMD ["make", "demo"]
