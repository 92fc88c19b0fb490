"""VirtualHome-Env's apartments as physical scenes for this robot: a scene source beside the
procedural generator (`importer.load_apartment_scene`). Its programs and the task suite built from
them are a task source in `embodied.tasks` (`virtualhome_programs`, `virtualhome_suite`), and the
import report is `embodied.bench.virtualhome_report`."""
