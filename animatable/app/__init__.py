"""The local web app: a Starlette server with a bounded job queue (`server`, `jobs`) and a three.js viewer
(`static/`; three.js itself is copied in from npm by `assets`)."""
