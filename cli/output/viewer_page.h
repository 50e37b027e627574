#pragma once
// Private to flotsam::scene: the fixed parts of view.html (html_viewer.h).
// The page is the head below, three.js in a <script>, the run's META and
// FRAMES in a <script>, then kViewerPageScript, which draws them.

namespace flotsam::cli {

/// From <!DOCTYPE html> to the opening of the body's scripts: the style and
/// the controls.
extern const char* const kViewerPageHead;
/// The player: reads META and FRAMES, builds the three.js scene, plays.
extern const char* const kViewerPageScript;

}  // namespace flotsam::cli
