# A cell image on Debian 12. It installs exactly what the bootstrap installs (bootstrap.sh is
# the one list of system and Python packages, and it fetches the model files), then runs the
# demo by default.
#   docker build -f docker/Dockerfile -t pointing-cell .
#   docker run --rm pointing-cell            # make demo
#   docker run --rm pointing-cell make test
FROM debian:bookworm
# Python's output unbuffered: `docker compose logs` shows each line when it is printed.
ENV PYTHONUNBUFFERED=1 DEBIAN_FRONTEND=noninteractive
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends make ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /cell
COPY . .
# apt's lists and pip's cache are not part of the image (the model files in ~/.cache/pointing-cell are)
RUN ./bootstrap.sh && rm -rf /var/lib/apt/lists/* /root/.cache/pip
CMD ["make", "demo"]
