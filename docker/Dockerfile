# A cell's images on Debian 12, each installed by bootstrap.sh (the one list of system and
# Python packages; it fetches the model files too):
#   runtime  what a real cell's nodes run on (`./bootstrap.sh --cell`: camera, speech, snap,
#            decision; no simulator)
#   sim      runtime plus the simulated cell's physics (`./bootstrap.sh`: pybullet): the
#            simulated nodes and `make demo`; the default image
#   test     sim plus what `make test` needs (`./bootstrap.sh --test`: the dev extra,
#            chromium), so the suite runs offline
#
#   docker build -f docker/Dockerfile -t pointing-cell .                        # sim
#   docker build -f docker/Dockerfile --target runtime -t pointing-cell-runtime .
#   docker build -f docker/Dockerfile --target test -t pointing-cell-test .
#   docker run --rm pointing-cell                     # make demo
#   docker run --rm --network none pointing-cell-test make test
FROM debian:bookworm AS runtime
# Python's output unbuffered: `docker compose logs` shows each line when it is printed.
ENV PYTHONUNBUFFERED=1 DEBIAN_FRONTEND=noninteractive
# Debian's python3-tf2-ros depends on libtf2-ros-dev, which pulls boost's and ROS's C++
# headers, static libraries, a compiler's run-time and its sanitizers (about 310 MB) that no
# node uses. dpkg keeps those packages installed, as apt requires, but writes none of these
# paths, nor documentation, manual pages or translations (the copyright files stay). Nothing
# here compiles: every Python package comes as a wheel.
RUN printf '%s\n' \
      'path-exclude=/usr/share/doc/*' 'path-include=/usr/share/doc/*/copyright' \
      'path-exclude=/usr/share/man/*' 'path-exclude=/usr/share/info/*' \
      'path-exclude=/usr/share/locale/*' 'path-include=/usr/share/locale/locale.alias' \
      'path-exclude=/usr/include/*' 'path-exclude=/usr/lib/x86_64-linux-gnu/*.a' \
      'path-exclude=/usr/lib/gcc/*' 'path-exclude=/usr/lib/x86_64-linux-gnu/lib*san.so*' \
      > /etc/dpkg/dpkg.cfg.d/cell-runtime \
    && apt-get update -qq && apt-get install -y -qq --no-install-recommends make ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /cell
COPY . .
# apt's lists, its .deb files and pip's cache are not part of the image (the model files in
# ~/.cache/pointing-cell are). Boost's twenty packages each carry the same 2 MB copyright file:
# identical copyright files become one file under many names (hard links).
RUN ./bootstrap.sh --cell && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /root/.cache/pip \
    && find /usr/share/doc -name copyright -size +64k -exec sha256sum {} + | sort | awk \
       '$1 == last { system("ln -f " first " " $2); next } { last = $1; first = $2 }'
CMD ["bash"]

FROM runtime AS sim
RUN ./bootstrap.sh && rm -rf /root/.cache/pip
CMD ["make", "demo"]

FROM sim AS test
RUN ./bootstrap.sh --test && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /root/.cache/pip
CMD ["make", "test"]

# The default image (the last stage) is the simulated cell's; the others are built when named.
FROM sim
