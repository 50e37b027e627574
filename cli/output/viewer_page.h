#pragma once
// Private to flotsam::scene: the fixed parts of view.html (html_viewer.h),
// kept as files in output/viewer/ (view_head.html, view.css, view.js) and
// made into these literals at build time (embed_viewer.cmake). The page is
// the head, three.js in a <script>, the run's META and FRAMES in a
// <script>, then kViewerPageScript, which draws them. The player draws with
// three.js r111 (the version Debian 12's libjs-three ships) and only its
// classic global build: the page must open from file://, where modules
// cannot be imported.

namespace flotsam::cli {

/// From <!DOCTYPE html> to the opening of the body's scripts: the style and
/// the controls.
extern const char* const kViewerPageHead;
/// The player: reads META and FRAMES, builds the three.js scene, plays.
extern const char* const kViewerPageScript;

}  // namespace flotsam::cli
