# otmorph's environment for `snakemake --sdm apptainer` (via a registry) or plain Docker.
# Built from the same requirements.lock as `make run`. Not built on the development
# machine (it has no container engine); see the README.
#   docker build -f containers/Dockerfile -t otmorph .
FROM debian:12-slim

# libusb for open3d; EGL/Mesa and OSMesa for offscreen rendering (pyrender, the paint shader)
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      python3.11 python3.11-venv libusb-1.0-0 \
      libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libgomp1 \
 && rm -rf /var/lib/apt/lists/*

ENV VIRTUAL_ENV=/opt/otmorph \
    PATH=/opt/otmorph/bin:$PATH \
    PYOPENGL_PLATFORM=egl
COPY requirements.lock pyproject.toml README.md LICENSE /src/otmorph/
COPY src /src/otmorph/src
RUN python3.11 -m venv $VIRTUAL_ENV \
 && pip install --no-cache-dir pip==25.3 setuptools==80.9.0 \
 && pip install --no-cache-dir --no-deps -r /src/otmorph/requirements.lock \
 && pip install --no-cache-dir --no-deps --no-build-isolation /src/otmorph \
 && pip check
